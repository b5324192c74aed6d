// firmware/canopen/cia402_drive.cpp: see cia402_drive.hpp. The table is CiA 402-2 section 6.3
// read from the master's side; transition numbers as in docs/epos4-facts.md section 4.
#include "firmware/canopen/cia402_drive.hpp"

namespace hip::canopen {

using cia402::State;
namespace cw = cia402::cw;

TransitionStep next_step(State from, DriveGoal goal) noexcept {
  const bool to_on = goal == DriveGoal::kReadyToSwitchOn || goal == DriveGoal::kSwitchedOn ||
                     goal == DriveGoal::kOperationEnabled;
  switch (from) {
    case State::kSwitchOnDisabled:
      if (to_on) return {cw::kShutdown, 2};
      if (goal == DriveGoal::kQuickStop) return {cw::kQuickStopCmd, 0};
      return {cw::kDisableVoltage, 0};
    case State::kReadyToSwitchOn:
      switch (goal) {
        case DriveGoal::kSwitchOnDisabled:
          return {cw::kDisableVoltage, 7};
        case DriveGoal::kReadyToSwitchOn:
          return {cw::kShutdown, 0};
        case DriveGoal::kSwitchedOn:
        case DriveGoal::kOperationEnabled:
          return {cw::kSwitchOnCmd, 3};
        case DriveGoal::kQuickStop:
          return {cw::kQuickStopCmd, 7};
      }
      break;
    case State::kSwitchedOn:
      switch (goal) {
        case DriveGoal::kSwitchOnDisabled:
          return {cw::kDisableVoltage, 10};
        case DriveGoal::kReadyToSwitchOn:
          return {cw::kShutdown, 6};
        case DriveGoal::kSwitchedOn:
          return {cw::kSwitchOnCmd, 0};
        case DriveGoal::kOperationEnabled:
          return {cw::kEnableOperationCmd, 4};
        case DriveGoal::kQuickStop:
          return {cw::kQuickStopCmd, 10};
      }
      break;
    case State::kOperationEnabled:
      switch (goal) {
        case DriveGoal::kSwitchOnDisabled:
          return {cw::kDisableVoltage, 9};
        case DriveGoal::kReadyToSwitchOn:
          return {cw::kShutdown, 8};
        case DriveGoal::kSwitchedOn:
          return {cw::kDisableOperation, 5};
        case DriveGoal::kOperationEnabled:
          return {cw::kEnableOperationCmd, 0};
        case DriveGoal::kQuickStop:
          return {cw::kQuickStopCmd, 11};
      }
      break;
    case State::kQuickStopActive:
      // 605A = 6 (drive_config.hpp writes it) keeps the drive here, holding zero speed with its
      // power stage on; Enable operation returns to Operation enabled without switching the
      // power off (16), every other goal leaves through Disable voltage (12).
      if (goal == DriveGoal::kQuickStop) return {cw::kQuickStopCmd, 0};
      if (goal == DriveGoal::kOperationEnabled) return {cw::kEnableOperationCmd, 16};
      return {cw::kDisableVoltage, 12};
    case State::kNotReadyToSwitchOn:   // 1 happens by itself
    case State::kFaultReactionActive:  // 14 happens by itself
    case State::kFault:                // 15 only through fault_reset()
    case State::kUnknown:
      return {cw::kDisableVoltage, 0};
  }
  return {cw::kDisableVoltage, 0};
}

bool goal_reached(State s, DriveGoal goal) noexcept {
  switch (goal) {
    case DriveGoal::kSwitchOnDisabled:
      return s == State::kSwitchOnDisabled;
    case DriveGoal::kReadyToSwitchOn:
      return s == State::kReadyToSwitchOn;
    case DriveGoal::kSwitchedOn:
      return s == State::kSwitchedOn;
    case DriveGoal::kOperationEnabled:
      return s == State::kOperationEnabled;
    case DriveGoal::kQuickStop:
      return s == State::kQuickStopActive || s == State::kSwitchOnDisabled;
  }
  return false;
}

void Cia402Drive::raise(DriveError e, hal::Nanos now) noexcept {
  if (error_.code != DriveError::kNone) return;  // keep the first cause
  error_ = DriveErrorInfo{e, state_, statusword_, last_emcy_, goal_, now};
}

void Cia402Drive::set_goal(DriveGoal g, hal::Nanos now) noexcept {
  goal_ = g;
  error_ = DriveErrorInfo{};
  step_pending_ = false;
  step_since_ = now;
}

void Cia402Drive::fault_reset(hal::Nanos now) noexcept {
  error_ = DriveErrorInfo{};
  resetting_ = true;
  reset_ = Reset::kLow;
  reset_since_ = now;
}

void Cia402Drive::on_statusword(std::uint16_t sw, hal::Nanos now) noexcept {
  const State s = cia402::decode_state(sw);
  const State before = state_;
  statusword_ = sw;
  have_sw_ = true;
  if (s == before) return;
  state_ = s;
  step_since_ = now;
  step_pending_ = false;
  if (s == State::kFault || s == State::kFaultReactionActive) {
    if (!resetting_) {
      raise(DriveError::kFault, now);
      goal_ = DriveGoal::kQuickStop;
    }
    return;
  }
  if (before == State::kOperationEnabled && goal_ == DriveGoal::kOperationEnabled) {
    // Left operation enabled without a command (quick stop by heartbeat loss, 6007, ...):
    // never re-enable by ourselves; hold the stop until the application asks again.
    raise(DriveError::kUnexpectedDisable, now);
    goal_ = DriveGoal::kQuickStop;
  }
}

std::uint16_t Cia402Drive::update(hal::Nanos now) noexcept {
  if (resetting_) {
    if (reset_ == Reset::kLow) {
      reset_ = Reset::kHigh;
      cw_ = cw::kDisableVoltage;  // bit 7 low first, so the next word is a rising edge
      return cw_;
    }
    if (state_ == State::kFault || state_ == State::kFaultReactionActive || !have_sw_) {
      if (now - reset_since_ > timeout_) {
        resetting_ = false;
        raise(DriveError::kFaultResetTimeout, now);
        cw_ = cw::kDisableVoltage;
        return cw_;
      }
      cw_ = cw::kFaultResetCmd;
      return cw_;
    }
    resetting_ = false;
    goal_ = DriveGoal::kSwitchOnDisabled;
    step_since_ = now;
  }
  if (!have_sw_) {
    if (goal_ != DriveGoal::kSwitchOnDisabled && now - step_since_ > timeout_) {
      raise(DriveError::kNoStatusword, now);
    }
    cw_ = cw::kDisableVoltage;
    return cw_;
  }
  if (state_ == State::kUnknown) raise(DriveError::kUnknownState, now);
  if (state_ == State::kFault || state_ == State::kFaultReactionActive)
    raise(DriveError::kFault, now);
  const TransitionStep step = next_step(state_, goal_);
  if (step.transition == 0) {
    step_pending_ = false;
  } else {
    if (!step_pending_) {
      step_pending_ = true;
      step_since_ = now;
    } else if (now - step_since_ > timeout_) {
      raise(DriveError::kTransitionTimeout, now);
    }
  }
  cw_ = step.controlword;
  if (cw_ == cw::kEnableOperationCmd) cw_ |= op_bits_;
  return cw_;
}

}  // namespace hip::canopen
