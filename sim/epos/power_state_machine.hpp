// sim/epos/power_state_machine.hpp: the CiA 402 power state machine from the device's side
// (IEC 61800-7-201 / CiA 402-2 section 6.2): the controlword decoding, transitions 0-16, the
// option codes 605A quick stop, 605B shutdown, 605C disable operation, 605E fault reaction and the
// stop ramps they select. Pure logic: the motion cascade executes the ramps and reports when the
// motor has stopped (stop_complete()).
//
// Transitions that end in a ramp (5 and 8 with 605C/605B = 1, 11 and 13 with a ramp option) keep
// the source state until the ramp ends, as the EPOS4 does: the statusword shows "operation enabled"
// while decelerating for disable operation, "quick stop active" during the quick stop and "fault
// reaction active" during the fault reaction.
#pragma once

#include <cstdint>

#include "firmware/canopen/cia402.hpp"

namespace hip::sim::epos {

// How the motor is brought to rest while a stop is pending.
enum class StopKind : std::uint8_t {
  kNone,           // follow the mode's targets
  kSlowDownRamp,   // ramp at 6084 profile deceleration
  kQuickStopRamp,  // ramp at 6085 quick stop deceleration
  kCurrentLimit,   // decelerate as fast as the current limit allows
  kHold,           // at rest, held at zero speed (quick stop active after the ramp, 605A 5..8)
};

struct OptionCodes {
  std::int16_t quick_stop = 6;         // 605A
  std::int16_t shutdown = 0;           // 605B
  std::int16_t disable_operation = 1;  // 605C
  std::int16_t fault_reaction = 2;     // 605E
};

class PowerStateMachine {
 public:
  using State = canopen::cia402::State;

  State state() const noexcept { return state_; }
  // Number (0..16) of the last transition taken, -1 before the first.
  int last_transition() const noexcept { return last_transition_; }
  StopKind stop() const noexcept { return stop_; }
  // Current flows in the motor (operation enabled, or a ramp/hold in progress).
  bool power_stage_enabled() const noexcept;
  // Operation enabled with no stop pending: the drive follows the mode's targets.
  bool following() const noexcept {
    return state_ == State::kOperationEnabled && stop_ == StopKind::kNone;
  }

  // Transition 0: power on / reset node; the drive initialises.
  void power_on() noexcept;
  // Transition 1: initialisation finished.
  void initialised() noexcept;
  // Processes a controlword (CiA 402 table 6.2): level commands plus the rising edge of bit 7.
  // fault_cause_active blocks transition 15. After an abort-connection quick stop, transition 16
  // waits for a controlword received after it (controlword_received()).
  void on_controlword(std::uint16_t cw, const OptionCodes& opt, bool fault_cause_active) noexcept;
  // A controlword arrived (RPDO or SDO write of 6040). The value a lost master left in 6040 is
  // not a command: the emulator evaluates 6040 every step, a drive acts on what it receives.
  void controlword_received() noexcept { forced_stop_ = false; }
  // Transition 13: a fault occurred (ignored while already in fault reaction or fault).
  void on_fault(const OptionCodes& opt) noexcept;
  // A communication loss with 6007 = 3, "quick stop command" (CiA 402 6007h): the drive executes
  // the Quick stop command, transition 11 with the 605A reaction. 605A = 5..8 stay in Quick stop
  // active at zero speed, power on; 1..4 disable when at rest (12); 0 coasts. A drive already in
  // Quick stop active continues its reaction.
  void on_abort_connection_quick_stop(const OptionCodes& opt) noexcept;
  // 6007 = 2: disable voltage command.
  void on_abort_connection_disable_voltage() noexcept;
  // The motion cascade reports that the pending ramp reached standstill.
  void stop_complete() noexcept;
  // Statusword bits 0-6 for the state (bit 4 voltage enabled while current can flow).
  std::uint16_t statusword_state_bits() const noexcept;

 private:
  // Enters a state; any ramp or pending transition of the state left behind ends with it.
  void go(State s, int transition) noexcept {
    state_ = s;
    last_transition_ = transition;
    stop_ = StopKind::kNone;
    pending_transition_ = -1;
    if (s != State::kQuickStopActive) forced_stop_ = false;
  }
  static StopKind ramp_of(std::int16_t option) noexcept;
  // Transition 11 with the 605A reaction (a Quick stop command in Operation enabled).
  void enter_quick_stop(const OptionCodes& opt) noexcept;

  State state_ = State::kNotReadyToSwitchOn;
  int last_transition_ = -1;
  StopKind stop_ = StopKind::kNone;
  // Transition committed when the pending ramp ends (5, 8, 12, 14), -1 none.
  int pending_transition_ = -1;
  bool forced_stop_ = false;
  bool previous_fault_reset_bit_ = false;
};

}  // namespace hip::sim::epos
