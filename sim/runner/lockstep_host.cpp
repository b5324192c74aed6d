// sim/runner/lockstep_host.cpp: see lockstep_host.hpp.
#include "sim/runner/lockstep_host.hpp"

#include <stdexcept>
#include <string_view>

#include "firmware/app/host_command_map.hpp"
#include "firmware/app/host_frame_check.hpp"
#include "firmware/app/host_protocol.hpp"

namespace hip::sim::runner {

namespace {

hal::CanFrame frame_of(std::uint32_t id) {
  return app::host::make_frame(*app::host::find_message(id));
}

// Fields named at compile time (app::host::signal: a name the table lacks fails the build).
void put(hal::CanFrame& f, const app::host::Signal& s, double v) {
  app::host::write_physical(f, s, v);
}

using app::host::command_frame;

}  // namespace

void LockstepHost::command(control::CommandType type, const Eigen::Vector3d& target,
                           control::JogFrame frame) {
  using control::CommandType;
  const std::uint8_t seq = seq_++;
  if (const app::host::CommandOnWire w = app::host::command_on_wire(type); w.in_command_frame) {
    return push(command_frame(w.command, seq, w.arg));
  }
  if (type == CommandType::kMoveTo) {
    hal::CanFrame f = frame_of(app::host::id::kMove);
    put(f, app::host::signal(app::host::id::kMove, "alpha"), target(0));
    put(f, app::host::signal(app::host::id::kMove, "beta"), target(1));
    put(f, app::host::signal(app::host::id::kMove, "gamma"), target(2));
    put(f, app::host::signal(app::host::id::kMove, "seq"), seq);
    app::host::seal(f);
    return push(f);
  }
  if (type == CommandType::kJog) {
    jog_frame_ = frame;
    return send_jog(target, frame);
  }
  throw std::invalid_argument("lockstep host: no host frame carries command 'none'");
}

void LockstepHost::emergency_stop(bool active) {
  if (active && !estop_) push(command_frame(app::host::Command::kEmergencyStop, seq_++));
  estop_ = active;
}

void LockstepHost::before_finish() {
  if (jog_streaming_) send_jog(jog_setpoint_, jog_frame_);
}

void LockstepHost::send_jog(const Eigen::Vector3d& rates, control::JogFrame frame) {
  hal::CanFrame f = frame_of(app::host::jog_id(frame));
  put(f, app::host::signal(app::host::id::kJog, "seq"), seq_++);
  for (int i = 0; i < 3; ++i) put(f, *app::host::kJogRates[i], rates(i));
  app::host::seal(f);
  push(f);
}

}  // namespace hip::sim::runner
