// firmware/control/hold_step.hpp: the target of a step of the held pose, for one motor's step
// response (the tuning procedure; firmware/control/step_metrics.hpp has its figures). The held
// pose's motor angles (inverse kinematics, eq. 1-6) with `amplitude` added to one motor; the
// other two keep theirs. Controller::step_hold_to then admits it only while enabled and idle
// (holding, nothing planned), to a pose inside the workspace, and the controller holds the new
// pose afterwards: a step never leaves the hold.
//
// The amplitude is bounded: a step is a torque demand of kp * A at once, so its size, not the
// gains, must keep it inside the torque limit for the default gains (0.2 rad, joint side).
#pragma once

#include <cmath>

#include "firmware/control/mode_machine.hpp"
#include "firmware/model/kinematics.hpp"

namespace hip::control {

inline constexpr double kMaxHoldStep = 0.2;  // rad, joint side

template <typename S>
struct HoldStepTarget {
  Refusal refusal = Refusal::kNone;
  model::Vec3<S> theta = model::Vec3<S>::Zero();  // joint-side motor angles after the step
};

// `motor` 1-3; refused (kInvalidArgument) outside 1-3, for a zero, non-finite or too large step,
// or a held pose without inverse kinematics.
template <typename S>
HoldStepTarget<S> hold_step_target(const model::Vec3<S>& q_held, int motor, S amplitude) noexcept {
  HoldStepTarget<S> r;
  if (motor < 1 || motor > 3 || !(std::abs(amplitude) > S(0)) ||
      !(std::abs(amplitude) <= static_cast<S>(kMaxHoldStep))) {
    r.refusal = Refusal::kInvalidArgument;
    return r;
  }
  const auto ik = model::inverse_kinematics(q_held);
  if (ik.status != model::KinStatus::kOk) {
    r.refusal = Refusal::kInvalidArgument;
    return r;
  }
  r.theta = ik.theta;
  r.theta(motor - 1) += amplitude;
  return r;
}

}  // namespace hip::control
