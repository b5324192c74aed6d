// firmware/control/recovery.hpp: recovery from any pose, in motor space. When the measured motor
// angles give no pose on the home branch (forward kinematics of eq. 6 fails), or the pose is near
// a singularity (a_margin or b_margin of eq. 7-8 below the planning margin) or outside the
// workspace, nothing planned in q-space can be trusted: the inverse kinematics may pick another
// branch and the platform-space jog maps rates through a J that blows up. What still holds is
// each motor's own angle. So the controller holds the measured theta per motor and lets the host
// jog one motor at a time at low speed, with a low PID torque on top of the gravity torque (when
// the pose is known and not near a singularity; near one, the PID alone: gravity then helps the
// joint down toward the hanging pose), until the pose is valid again with a margin (recovery_over
// below); then q-space control resumes at the measured pose.
//
// The exit has hysteresis. The supervisor latches workspace_limit at the exact limits and
// singularity below its margin (0.05) under q-space control; recovery ends only with both
// singularity margins at the planning margin (0.1) and the pose exit_margin inside every workspace
// limit. Leaving exactly at the limit, the hand-over from the recovery jog (moving, low PID
// torque) to the q-space hold lets gravity sag the pose back across the limit: workspace_limit
// latched again at once and the operator was back in recovery. exit_margin (2 degrees) is far
// more than the sag of that hand-over and still small beside the workspace (90 degrees or more per
// axis), so the joint is handed over where the supervisor will not fire.
//
// Used by controller.hpp: MotorSpaceJog is the desired motor state while recovering, recovery_over
// the exit test, recovery_cause the condition the status reports.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "firmware/control/fault_codes.hpp"
#include "firmware/control/trajectory_sample.hpp"

namespace hip::control {

template <typename S>
struct RecoveryLimits {
  S max_rate = S(0.25);     // rad/s per motor (joint side), a slow, watchable jog
  S acceleration = S(0.5);  // rad/s^2 of its ramp
  S pid_torque = S(0.15);   // N m at the motor shaft: the PID's share on top of the gravity torque
  S exit_margin = S(0.0349);  // rad (2 degrees) inside every workspace limit before recovery ends
};

// Which singularity the measured pose is nearest (jacobian.hpp's two margins): type 1, the
// inverse-kinematic one (a_margin, the diagonal of A), or type 2, the direct-kinematic one
// (b_margin = |det M|), where the platform gains a motion the locked motors do not resist.
enum class SingularityType : std::uint8_t { kNone = 0, kInverse = 1, kDirect = 2 };

template <typename S>
constexpr SingularityType nearest_singularity(S a_margin, S b_margin) noexcept {
  return a_margin <= b_margin ? SingularityType::kInverse : SingularityType::kDirect;
}

// Why the controller is recovering (what the status reports); kNone: it is not.
template <typename S>
struct RecoveryStatus {
  bool active = false;
  FaultCode cause = FaultCode::kNone;  // kinematics_failure, singularity or workspace_limit
  S a_margin = S(1), b_margin = S(1);  // at the measured pose (the singularity it is near)
  SingularityType nearest() const noexcept { return nearest_singularity(a_margin, b_margin); }
  S margin() const noexcept { return a_margin < b_margin ? a_margin : b_margin; }
};

// The pose is valid for q-space control: a pose on the home branch, both margins at or above
// `margin` (the planning margin, so a motion can be planned from there), inside the workspace.
template <typename S>
constexpr FaultCode recovery_cause(bool kinematics_ok, S a_margin, S b_margin, S margin,
                                   bool in_workspace) noexcept {
  if (!kinematics_ok) return FaultCode::kKinematicsFailure;
  if (a_margin < margin || b_margin < margin) return FaultCode::kSingularity;
  if (!in_workspace) return FaultCode::kWorkspaceLimit;
  return FaultCode::kNone;
}

// Recovery may end: the pose is valid (recovery_cause is none) and exit_margin inside every
// workspace limit (the hysteresis above).
constexpr bool recovery_over(FaultCode cause, bool inside_by_exit_margin) noexcept {
  return cause == FaultCode::kNone && inside_by_exit_margin;
}

// The desired motor angles while recovering: held, or jogged per motor with a ramped rate.
template <typename S>
class MotorSpaceJog {
 public:
  void start(const Vec3<S>& theta) noexcept {
    theta_ = theta;
    rate_.setZero();
  }
  // One cycle: the rate ramps toward the setpoint (clamped) when `run`, else toward zero.
  void step(const Vec3<S>& setpoint, bool run, const RecoveryLimits<S>& lim, S dt) noexcept {
    const S dv = lim.acceleration * dt;
    for (int i = 0; i < 3; ++i) {
      const S sp = run && std::isfinite(setpoint[i])
                       ? std::clamp(setpoint[i], -lim.max_rate, lim.max_rate)
                       : S(0);
      const S before = rate_[i];
      rate_[i] += std::clamp(sp - rate_[i], -dv, dv);
      theta_[i] += (before + rate_[i]) * (dt / S(2));
    }
  }
  bool at_rest() const noexcept { return rate_.cwiseAbs().maxCoeff() == S(0); }
  const Vec3<S>& theta() const noexcept { return theta_; }
  const Vec3<S>& rate() const noexcept { return rate_; }

 private:
  Vec3<S> theta_ = Vec3<S>::Zero();
  Vec3<S> rate_ = Vec3<S>::Zero();
};

}  // namespace hip::control
