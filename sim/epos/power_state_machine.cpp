// sim/epos/power_state_machine.cpp: CiA 402 device-side transitions 0-16 and option codes.
// Command decoding (CiA 402-2 table 6.2; bit 7 = 0 in every command):
//   shutdown 0xxx x110, switch on 0xxx 0111, enable operation 0xxx 1111,
//   disable voltage 0xxx xx0x, quick stop 0xxx x01x, disable operation 0xxx 0111,
//   fault reset: rising edge of bit 7.
#include "sim/epos/power_state_machine.hpp"

namespace hip::sim::epos {

namespace {
constexpr bool is_disable_voltage(std::uint16_t cw) { return (cw & 0x02) == 0x00; }
constexpr bool is_quick_stop(std::uint16_t cw) { return (cw & 0x06) == 0x02; }
constexpr bool is_shutdown(std::uint16_t cw) { return (cw & 0x07) == 0x06; }
constexpr bool is_switch_on(std::uint16_t cw) { return (cw & 0x0F) == 0x07; }  // = disable op
constexpr bool is_enable_operation(std::uint16_t cw) { return (cw & 0x0F) == 0x0F; }
}  // namespace

bool PowerStateMachine::power_stage_enabled() const noexcept {
  switch (state_) {
    case State::kOperationEnabled:
    case State::kQuickStopActive:
      return true;
    case State::kFaultReactionActive:
      return stop_ != StopKind::kNone;
    default:
      return false;
  }
}

StopKind PowerStateMachine::ramp_of(std::int16_t option) noexcept {
  switch (option) {
    case 1:
    case 5:
      return StopKind::kSlowDownRamp;
    case 2:
    case 6:
      return StopKind::kQuickStopRamp;
    case 3:
    case 4:
    case 7:
    case 8:
      return StopKind::kCurrentLimit;
    default:
      return StopKind::kNone;  // 0: disable drive function, the motor coasts
  }
}

void PowerStateMachine::power_on() noexcept {
  stop_ = StopKind::kNone;
  pending_transition_ = -1;
  forced_stop_ = false;
  previous_fault_reset_bit_ = false;
  go(State::kNotReadyToSwitchOn, 0);
}

void PowerStateMachine::initialised() noexcept {
  if (state_ == State::kNotReadyToSwitchOn) go(State::kSwitchOnDisabled, 1);
}

void PowerStateMachine::on_controlword(std::uint16_t cw, const OptionCodes& opt,
                                       bool fault_cause_active) noexcept {
  const bool reset_bit = cw & 0x80;
  const bool reset_edge = reset_bit && !previous_fault_reset_bit_;
  previous_fault_reset_bit_ = reset_bit;

  if (state_ == State::kFault) {
    if (reset_edge && !fault_cause_active) go(State::kSwitchOnDisabled, 15);
    return;
  }
  if (reset_bit || state_ == State::kFaultReactionActive || state_ == State::kNotReadyToSwitchOn) {
    return;
  }

  switch (state_) {
    case State::kSwitchOnDisabled:
      if (is_shutdown(cw)) go(State::kReadyToSwitchOn, 2);
      break;
    case State::kReadyToSwitchOn:
      if (is_disable_voltage(cw) || is_quick_stop(cw)) {
        go(State::kSwitchOnDisabled, 7);
      } else if (is_enable_operation(cw)) {
        go(State::kSwitchedOn, 3);  // 3 and 4 in one step, as the EPOS4 does
        go(State::kOperationEnabled, 4);
      } else if (is_switch_on(cw)) {
        go(State::kSwitchedOn, 3);
      }
      break;
    case State::kSwitchedOn:
      if (is_disable_voltage(cw) || is_quick_stop(cw)) {
        go(State::kSwitchOnDisabled, 10);
      } else if (is_shutdown(cw)) {
        go(State::kReadyToSwitchOn, 6);
      } else if (is_enable_operation(cw)) {
        go(State::kOperationEnabled, 4);
      }
      break;
    case State::kOperationEnabled:
      if (is_disable_voltage(cw)) {
        go(State::kSwitchOnDisabled, 9);  // coast
      } else if (is_quick_stop(cw)) {
        enter_quick_stop(opt);
      } else if (is_shutdown(cw)) {
        if (opt.shutdown == 1) {
          stop_ = StopKind::kSlowDownRamp;
          pending_transition_ = 8;
        } else {
          go(State::kReadyToSwitchOn, 8);
        }
      } else if (is_switch_on(cw)) {
        if (opt.disable_operation == 1) {
          stop_ = StopKind::kSlowDownRamp;
          pending_transition_ = 5;
        } else {
          go(State::kSwitchedOn, 5);
        }
      } else if (is_enable_operation(cw) && pending_transition_ >= 0) {
        stop_ = StopKind::kNone;  // a ramp for 5 or 8 is cancelled by enable operation
        pending_transition_ = -1;
      }
      break;
    case State::kQuickStopActive:
      if (is_disable_voltage(cw)) {
        go(State::kSwitchOnDisabled, 12);
      } else if (is_enable_operation(cw) && !forced_stop_ && opt.quick_stop >= 5 &&
                 opt.quick_stop <= 8 && pending_transition_ < 0) {
        go(State::kOperationEnabled, 16);
      }
      break;
    default:
      break;
  }
}

void PowerStateMachine::on_fault(const OptionCodes& opt) noexcept {
  if (state_ == State::kFaultReactionActive || state_ == State::kFault) return;
  const bool was_powered = power_stage_enabled();
  go(State::kFaultReactionActive, 13);
  stop_ = was_powered && opt.fault_reaction == 1   ? StopKind::kSlowDownRamp
          : was_powered && opt.fault_reaction == 2 ? StopKind::kQuickStopRamp
                                                   : StopKind::kNone;
  pending_transition_ = 14;
}

void PowerStateMachine::enter_quick_stop(const OptionCodes& opt) noexcept {
  go(State::kQuickStopActive, 11);
  stop_ = ramp_of(opt.quick_stop);
  if (opt.quick_stop >= 0 && opt.quick_stop <= 4) pending_transition_ = 12;
  if (stop_ == StopKind::kNone) go(State::kSwitchOnDisabled, 12);  // 605A = 0: coast
}

void PowerStateMachine::on_abort_connection_quick_stop(const OptionCodes& opt) noexcept {
  switch (state_) {
    case State::kReadyToSwitchOn:
      go(State::kSwitchOnDisabled, 7);
      break;
    case State::kSwitchedOn:
      go(State::kSwitchOnDisabled, 10);
      break;
    case State::kOperationEnabled:
      enter_quick_stop(opt);
      if (state_ == State::kQuickStopActive) forced_stop_ = true;
      break;
    case State::kQuickStopActive:
      forced_stop_ = true;
      break;
    default:
      break;
  }
}

void PowerStateMachine::on_abort_connection_disable_voltage() noexcept {
  switch (state_) {
    case State::kReadyToSwitchOn:
      go(State::kSwitchOnDisabled, 7);
      break;
    case State::kSwitchedOn:
      go(State::kSwitchOnDisabled, 10);
      break;
    case State::kOperationEnabled:
      go(State::kSwitchOnDisabled, 9);
      break;
    case State::kQuickStopActive:
      go(State::kSwitchOnDisabled, 12);
      break;
    default:
      break;
  }
}

void PowerStateMachine::stop_complete() noexcept {
  switch (pending_transition_) {
    case 5:
      go(State::kSwitchedOn, 5);
      break;
    case 8:
      go(State::kReadyToSwitchOn, 8);
      break;
    case 12:
      go(State::kSwitchOnDisabled, 12);
      break;
    case 14:
      go(State::kFault, 14);
      break;
    default:
      if (state_ == State::kQuickStopActive) stop_ = StopKind::kHold;
      return;
  }
}

std::uint16_t PowerStateMachine::statusword_state_bits() const noexcept {
  std::uint16_t sw = canopen::cia402::state_bits(state_);
  if (power_stage_enabled()) sw |= canopen::cia402::sw::kVoltageEnabled;
  return sw;
}

}  // namespace hip::sim::epos
