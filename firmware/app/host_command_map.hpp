// firmware/app/host_command_map.hpp: the one mapping between the host protocol's wire vocabulary
// (host_protocol.hpp: Command numbers, the jog identifiers) and the control core's
// (mode_machine.hpp CommandType, trajectory_jog.hpp JogFrame). The controller's decoder and
// every sender (the lockstep host, the tests' rigs) go through these functions, so the two
// numberings meet in this file only. The switches have no default: a new enumerator on either
// side fails the build (-Wswitch, -Werror) until it is mapped here.
#pragma once

#include <cstdint>

#include "firmware/app/host_protocol.hpp"
#include "firmware/control/mode_machine.hpp"
#include "firmware/control/trajectory_jog.hpp"

namespace hip::app::host {

// The jog frame is carried by the identifier: HostJog per motor, HostJogAxis per platform axis.
constexpr std::uint32_t jog_id(control::JogFrame f) noexcept {
  switch (f) {
    case control::JogFrame::kMotor:
      return id::kJog;
    case control::JogFrame::kPlatform:
      return id::kJogAxis;
  }
  return id::kJogAxis;
}

// The jog frame of a HostJog / HostJogAxis identifier (the decoder admits only those two here).
constexpr control::JogFrame jog_frame_of(std::uint32_t jog_message_id) noexcept {
  return jog_message_id == id::kJog ? control::JogFrame::kMotor : control::JogFrame::kPlatform;
}

// Both jog messages have HostJog's layout (the decoder reads either with HostJog's fields), so one
// set of handles writes and reads them; the rates named at compile time.
// By index, not through find_message: GCC does not take a table pointer's comparison with nullptr
// as a constant expression when the sanitizers are on (scripts/hip sanitize).
consteval bool same_layout(std::uint32_t a, std::uint32_t b) {
  const std::size_t none = kMessages.size();
  std::size_t ia = none, ib = none;
  for (std::size_t i = 0; i < kMessages.size(); ++i) {
    if (kMessages[i].id == a) ia = i;
    if (kMessages[i].id == b) ib = i;
  }
  if (ia == none || ib == none) return false;
  const Message& ma = kMessages[ia];
  const Message& mb = kMessages[ib];
  if (ma.length != mb.length || ma.signals.size() != mb.signals.size()) return false;
  for (std::size_t i = 0; i < ma.signals.size(); ++i) {
    const Signal& x = ma.signals[i];
    const Signal& y = mb.signals[i];
    if (x.name != y.name || x.start_byte != y.start_byte || x.bits != y.bits ||
        x.is_signed != y.is_signed || x.is_float != y.is_float || x.scale != y.scale ||
        x.min != y.min || x.max != y.max)
      return false;
  }
  return true;
}
static_assert(same_layout(id::kJog, id::kJogAxis), "HostJog and HostJogAxis must share one layout");
inline constexpr const Signal* kJogRates[3] = {
    &signal(id::kJog, "rate1"), &signal(id::kJog, "rate2"), &signal(id::kJog, "rate3")};

// A wire command number the table defines (the decoder refuses every other byte).
constexpr bool known_command(std::uint8_t wire) noexcept {
  switch (static_cast<Command>(wire)) {
    case Command::kEnable:
    case Command::kDisable:
    case Command::kFaultReset:
    case Command::kEmergencyStop:
    case Command::kHold:
    case Command::kRunTrajectory:
    case Command::kTableBegin:
    case Command::kTableFinish:
    case Command::kHome:
    case Command::kMoveDuration:
    case Command::kStep:
      return true;
  }
  return false;
}

// The controller command a HostCommand frame carries. kNone: the host server acts on the frame
// itself (table upload, move duration, step), or the argument is out of range (run trajectory: 0
// the paper's, 1 the loaded table).
constexpr control::CommandType command_of(Command c, std::uint16_t arg) noexcept {
  using control::CommandType;
  switch (c) {
    case Command::kEnable:
      return CommandType::kEnable;
    case Command::kDisable:
      return CommandType::kDisable;
    case Command::kFaultReset:
      return CommandType::kReset;
    case Command::kEmergencyStop:
      return CommandType::kEmergencyStop;
    case Command::kHold:
      return CommandType::kStop;
    case Command::kRunTrajectory:
      return arg == 0   ? CommandType::kRunPaper
             : arg == 1 ? CommandType::kRunTable
                        : CommandType::kNone;
    case Command::kHome:
      return CommandType::kHome;
    case Command::kTableBegin:
    case Command::kTableFinish:
    case Command::kMoveDuration:
    case Command::kStep:
      return CommandType::kNone;
  }
  return CommandType::kNone;
}

// The HostCommand frame that carries a controller command, if one does: a move has its own message
// (HostMove), a jog its own two (jog_id), and kNone none.
struct CommandOnWire {
  bool in_command_frame = false;
  Command command = Command::kEnable;
  std::uint16_t arg = 0;
};

constexpr CommandOnWire command_on_wire(control::CommandType t) noexcept {
  using control::CommandType;
  switch (t) {
    case CommandType::kEnable:
      return {true, Command::kEnable, 0};
    case CommandType::kDisable:
      return {true, Command::kDisable, 0};
    case CommandType::kReset:
      return {true, Command::kFaultReset, 0};
    case CommandType::kEmergencyStop:
      return {true, Command::kEmergencyStop, 0};
    case CommandType::kStop:
      return {true, Command::kHold, 0};
    case CommandType::kRunPaper:
      return {true, Command::kRunTrajectory, 0};
    case CommandType::kRunTable:
      return {true, Command::kRunTrajectory, 1};
    case CommandType::kHome:
      return {true, Command::kHome, 0};
    case CommandType::kNone:
    case CommandType::kMoveTo:
    case CommandType::kJog:
      return {};
  }
  return {};
}

}  // namespace hip::app::host
