// firmware/canopen/cia402.hpp: CiA 402 (IEC 61800-7-201) drive profile constants shared by the
// master's Cia402Drive and the EPOS4 emulator: controlword commands, statusword bits, the power
// state machine's states decoded by mask in one place, and the modes of operation.
#pragma once

#include <cstdint>
#include <string_view>

namespace hip::canopen::cia402 {

// Controlword (6040) bits and commands (bits 7, 3, 2, 1, 0).
namespace cw {
inline constexpr std::uint16_t kSwitchOn = 1u << 0;
inline constexpr std::uint16_t kEnableVoltage = 1u << 1;
inline constexpr std::uint16_t kQuickStop = 1u << 2;  // active low
inline constexpr std::uint16_t kEnableOperation = 1u << 3;
inline constexpr std::uint16_t kNewSetPoint = 1u << 4;           // PP: rising edge takes 607A
inline constexpr std::uint16_t kChangeSetImmediately = 1u << 5;  // PP: replace, do not queue
inline constexpr std::uint16_t kRelative = 1u << 6;    // PP: 607A relative to the last target
inline constexpr std::uint16_t kFaultReset = 1u << 7;  // rising edge
inline constexpr std::uint16_t kHalt = 1u << 8;
inline constexpr std::uint16_t kHomingStart = 1u << 4;  // homing mode: 1 runs, 0 interrupts

inline constexpr std::uint16_t kShutdown = 0x0006;            // transitions 2, 6, 8
inline constexpr std::uint16_t kSwitchOnCmd = 0x0007;         // transition 3
inline constexpr std::uint16_t kEnableOperationCmd = 0x000F;  // 4, 16 (and 3+4)
inline constexpr std::uint16_t kDisableOperation = 0x0007;    // 5
inline constexpr std::uint16_t kDisableVoltage = 0x0000;      // 7, 9, 10, 12
inline constexpr std::uint16_t kQuickStopCmd = 0x0002;        // 7, 10, 11
inline constexpr std::uint16_t kFaultResetCmd = 0x0080;       // 15 (rising edge of bit 7)
}  // namespace cw

// Statusword (6041) bits.
namespace sw {
inline constexpr std::uint16_t kReadyToSwitchOn = 1u << 0;
inline constexpr std::uint16_t kSwitchedOn = 1u << 1;
inline constexpr std::uint16_t kOperationEnabled = 1u << 2;
inline constexpr std::uint16_t kFault = 1u << 3;
inline constexpr std::uint16_t kVoltageEnabled = 1u << 4;
inline constexpr std::uint16_t kQuickStop = 1u << 5;  // active low: 0 = quick stop active
inline constexpr std::uint16_t kSwitchOnDisabled = 1u << 6;
inline constexpr std::uint16_t kWarning = 1u << 7;
inline constexpr std::uint16_t kRemote = 1u << 9;
inline constexpr std::uint16_t kTargetReached = 1u << 10;
inline constexpr std::uint16_t kInternalLimit = 1u << 11;
inline constexpr std::uint16_t kFollowsCommand = 1u << 12;  // CSP/CSV/CST: drive follows command
inline constexpr std::uint16_t kSetPointAcknowledge = 1u << 12;  // PP: the same bit
inline constexpr std::uint16_t kFollowingError = 1u << 13;       // CSP
// Homing mode (6060 = 6): controlword bit 4 starts it (0 interrupts it); statusword bit 10
// target reached, 12 homing attained, 13 homing error.
inline constexpr std::uint16_t kHomingAttained = 1u << 12;
inline constexpr std::uint16_t kHomingError = 1u << 13;
inline constexpr std::uint16_t kHomed = 1u << 15;
}  // namespace sw

enum class State : std::uint8_t {
  kNotReadyToSwitchOn,
  kSwitchOnDisabled,
  kReadyToSwitchOn,
  kSwitchedOn,
  kOperationEnabled,
  kQuickStopActive,
  kFaultReactionActive,
  kFault,
  kUnknown,
};

// Decodes the power state from a statusword (CiA 402 table, masks 0x4F / 0x6F).
constexpr State decode_state(std::uint16_t statusword) noexcept {
  const std::uint16_t m4f = statusword & 0x4F;
  const std::uint16_t m6f = statusword & 0x6F;
  if (m4f == 0x00) return State::kNotReadyToSwitchOn;
  if (m4f == 0x40) return State::kSwitchOnDisabled;
  if (m4f == 0x0F) return State::kFaultReactionActive;
  if (m4f == 0x08) return State::kFault;
  if (m6f == 0x21) return State::kReadyToSwitchOn;
  if (m6f == 0x23) return State::kSwitchedOn;
  if (m6f == 0x27) return State::kOperationEnabled;
  if (m6f == 0x07) return State::kQuickStopActive;
  return State::kUnknown;
}

// The state bits (mask 0x6F) a device reports in each state; other bits are OR-ed in.
constexpr std::uint16_t state_bits(State s) noexcept {
  switch (s) {
    case State::kNotReadyToSwitchOn:
      return 0x0000;
    case State::kSwitchOnDisabled:
      return 0x0040;
    case State::kReadyToSwitchOn:
      return 0x0021;
    case State::kSwitchedOn:
      return 0x0023;
    case State::kOperationEnabled:
      return 0x0027;
    case State::kQuickStopActive:
      return 0x0007;
    case State::kFaultReactionActive:
      return 0x000F;
    case State::kFault:
      return 0x0008;
    case State::kUnknown:
      return 0x0000;
  }
  return 0;
}

constexpr std::string_view state_name(State s) noexcept {
  switch (s) {
    case State::kNotReadyToSwitchOn:
      return "not ready to switch on";
    case State::kSwitchOnDisabled:
      return "switch on disabled";
    case State::kReadyToSwitchOn:
      return "ready to switch on";
    case State::kSwitchedOn:
      return "switched on";
    case State::kOperationEnabled:
      return "operation enabled";
    case State::kQuickStopActive:
      return "quick stop active";
    case State::kFaultReactionActive:
      return "fault reaction active";
    case State::kFault:
      return "fault";
    case State::kUnknown:
      return "unknown";
  }
  return "unknown";
}

// Modes of operation (6060 / 6061).
enum class Mode : std::int8_t {
  kNone = 0,
  kProfilePosition = 1,
  kProfileVelocity = 3,
  kHoming = 6,
  kCyclicSyncPosition = 8,
  kCyclicSyncVelocity = 9,
  kCyclicSyncTorque = 10,
};

}  // namespace hip::canopen::cia402
