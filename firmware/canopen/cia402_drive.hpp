// firmware/canopen/cia402_drive.hpp: the CiA 402 power state machine seen from the master
// (IEC 61800-7-201 / CiA 402-2 figure "state machine", transitions 2-12, 15, 16).
// The master sets a goal (enabled, disabled, quick stop, voltage off) or requests a fault reset;
// each cycle it feeds the latest statusword and asks for the controlword to send. The controlword
// follows the transition table one step at a time (shutdown -> switch on -> enable operation), a
// step that does not complete within the transition timeout is an error, and every error carries
// the state, the statusword and the last EMCY code at the moment it happened (a fixed-size value:
// names come from constexpr lookups, nothing is formatted here).
#pragma once

#include <cstdint>
#include <string_view>

#include "firmware/canopen/cia402.hpp"
#include "hal/can.hpp"

namespace hip::canopen {

enum class DriveGoal : std::uint8_t {
  kSwitchOnDisabled,  // disable voltage (0x0000)
  kReadyToSwitchOn,   // "disable": shutdown (0x0006), power stage off, 605B reaction
  kSwitchedOn,
  kOperationEnabled,  // "enable"
  kQuickStop,         // quick stop (0x0002): reaction 605A; a stopped drive counts as done
};

enum class DriveError : std::uint8_t {
  kNone,
  kTransitionTimeout,  // a commanded transition did not happen in time
  kFault,              // the drive is in Fault / Fault reaction active
  kFaultResetTimeout,  // fault reset did not clear the fault
  kUnknownState,       // statusword does not decode to a CiA 402 state
  kUnexpectedDisable,  // left Operation enabled without being told to
  kHeartbeatLost,      // set by the master from its heartbeat consumer
  kNoStatusword,       // no statusword received at all
};

constexpr std::string_view drive_error_name(DriveError e) noexcept {
  switch (e) {
    case DriveError::kNone:
      return "none";
    case DriveError::kTransitionTimeout:
      return "state transition timed out";
    case DriveError::kFault:
      return "drive fault";
    case DriveError::kFaultResetTimeout:
      return "fault reset did not clear the fault";
    case DriveError::kUnknownState:
      return "statusword decodes to no CiA 402 state";
    case DriveError::kUnexpectedDisable:
      return "drive left operation enabled by itself";
    case DriveError::kHeartbeatLost:
      return "drive heartbeat lost";
    case DriveError::kNoStatusword:
      return "no statusword received";
  }
  return "unknown";
}

constexpr std::string_view drive_goal_name(DriveGoal g) noexcept {
  switch (g) {
    case DriveGoal::kSwitchOnDisabled:
      return "switch on disabled";
    case DriveGoal::kReadyToSwitchOn:
      return "ready to switch on";
    case DriveGoal::kSwitchedOn:
      return "switched on";
    case DriveGoal::kOperationEnabled:
      return "operation enabled";
    case DriveGoal::kQuickStop:
      return "quick stop";
  }
  return "unknown";
}

struct DriveErrorInfo {
  DriveError code = DriveError::kNone;
  cia402::State state = cia402::State::kUnknown;  // state when the error was raised
  std::uint16_t statusword = 0;
  std::uint16_t last_emcy = 0;  // 0 = none seen
  DriveGoal goal = DriveGoal::kSwitchOnDisabled;
  hal::Nanos time = 0;
  std::string_view name() const noexcept { return drive_error_name(code); }
  std::string_view state_name() const noexcept { return cia402::state_name(state); }
};

// One step of the transition table: the controlword that moves `from` towards `goal`.
struct TransitionStep {
  std::uint16_t controlword;
  int transition;  // CiA 402 transition number, 0 = hold (already there / wait for the drive)
};

// The table (exposed for the table-driven tests and for review).
TransitionStep next_step(cia402::State from, DriveGoal goal) noexcept;

// True when `s` satisfies `goal`.
bool goal_reached(cia402::State s, DriveGoal goal) noexcept;

class Cia402Drive {
 public:
  static constexpr hal::Nanos kDefaultTransitionTimeout = 100'000'000;  // 100 ms per step

  explicit Cia402Drive(hal::Nanos transition_timeout = kDefaultTransitionTimeout) noexcept
      : timeout_(transition_timeout) {}

  void set_goal(DriveGoal g, hal::Nanos now) noexcept;
  void enable(hal::Nanos now) noexcept { set_goal(DriveGoal::kOperationEnabled, now); }
  void disable(hal::Nanos now) noexcept { set_goal(DriveGoal::kReadyToSwitchOn, now); }
  void quick_stop(hal::Nanos now) noexcept { set_goal(DriveGoal::kQuickStop, now); }
  void disable_voltage(hal::Nanos now) noexcept { set_goal(DriveGoal::kSwitchOnDisabled, now); }
  // Fault reset: one controlword with bit 7 low, then bit 7 high (the rising edge) held until the
  // drive leaves Fault; afterwards the goal is Switch on disabled. Clears the error.
  void fault_reset(hal::Nanos now) noexcept;

  // The operation-mode bits (4-6, 8 of the controlword: homing start, PP set-point, halt) sent
  // with "enable operation" while the drive is at or going to Operation enabled; 0 otherwise.
  void set_operation_bits(std::uint16_t bits) noexcept { op_bits_ = bits & kOperationBitsMask; }
  static constexpr std::uint16_t kOperationBitsMask = 0x0170;

  void on_statusword(std::uint16_t sw, hal::Nanos now) noexcept;
  void on_emcy(std::uint16_t code) noexcept { last_emcy_ = code; }
  void on_heartbeat_lost(hal::Nanos now) noexcept { raise(DriveError::kHeartbeatLost, now); }

  // The controlword to send now; also runs the timeouts. Call once per cycle.
  std::uint16_t update(hal::Nanos now) noexcept;

  cia402::State state() const noexcept { return state_; }
  std::uint16_t statusword() const noexcept { return statusword_; }
  DriveGoal goal() const noexcept { return goal_; }
  bool at_goal() const noexcept { return have_sw_ && !resetting_ && goal_reached(state_, goal_); }
  bool operation_enabled() const noexcept { return state_ == cia402::State::kOperationEnabled; }
  const DriveErrorInfo& error() const noexcept { return error_; }
  bool has_error() const noexcept { return error_.code != DriveError::kNone; }
  std::uint16_t controlword() const noexcept { return cw_; }
  std::uint16_t last_emcy() const noexcept { return last_emcy_; }

 private:
  void raise(DriveError e, hal::Nanos now) noexcept;

  hal::Nanos timeout_;
  DriveGoal goal_ = DriveGoal::kSwitchOnDisabled;
  cia402::State state_ = cia402::State::kUnknown;
  std::uint16_t statusword_ = 0;
  bool have_sw_ = false;
  std::uint16_t cw_ = cia402::cw::kDisableVoltage;
  hal::Nanos step_since_ = 0;  // when the current pending step started
  bool step_pending_ = false;
  enum class Reset : std::uint8_t { kNone, kLow, kHigh } reset_ = Reset::kNone;
  bool resetting_ = false;
  hal::Nanos reset_since_ = 0;
  std::uint16_t last_emcy_ = 0;
  DriveErrorInfo error_{};
  std::uint16_t op_bits_ = 0;
};

}  // namespace hip::canopen
