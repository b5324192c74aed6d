// firmware/control/motion_validator.hpp: checks a planned motion over its whole length before it
// may start: every plan_check_interval seconds of it, the pose must be inside the workspace
// (Table 1's map), the inverse kinematics regular, both singularity margins above the planning
// margin and every motor rate below the speed limit (30 r/min, Table 1). The work is spread over
// cycles (plan_checks_per_cycle samples each, controller_io.hpp), so accepting a 10 s trajectory
// never makes one cycle long; the host's reply comes when the check ends (a 10 s motion at the
// default 0.01 s interval and 8 checks per cycle: 125 cycles).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "firmware/control/controller_io.hpp"
#include "firmware/control/trajectory_player.hpp"
#include "firmware/control/workspace_check.hpp"
#include "firmware/model/jacobian.hpp"
#include "firmware/model/kinematics.hpp"

namespace hip::control {

template <typename S, std::size_t TableN>
class MotionValidator {
 public:
  using Player = TrajectoryPlayer<S, TableN>;
  enum class Progress : std::uint8_t { kIdle, kChecking, kPassed, kFailed };

  bool busy() const noexcept { return busy_; }
  const Player& motion() const noexcept { return motion_; }
  Player& motion() noexcept { return motion_; }  // plan into it, then start()
  const HostCommand<S>& command() const noexcept { return command_; }
  Refusal refusal() const noexcept { return refusal_; }
  void cancel() noexcept { busy_ = false; }

  void start(const HostCommand<S>& c) noexcept {
    command_ = c;
    index_ = 0;
    busy_ = true;
    refusal_ = Refusal::kNone;
  }

  // Checks the next batch; kPassed / kFailed once, when the whole motion has been checked.
  Progress advance(const ControllerConfig<S>& cfg) noexcept {
    if (!busy_) return Progress::kIdle;
    const S total = motion_.total_duration();
    const S step = cfg.plan_check_interval > S(0) ? cfg.plan_check_interval : S(0.01);
    const int n = static_cast<int>(std::ceil(total / step));
    for (int k = 0; k < cfg.plan_checks_per_cycle && index_ <= n; ++k, ++index_) {
      refusal_ = check(cfg, motion_.sample(std::min(total, S(index_) * step)).s);
      if (refusal_ != Refusal::kNone) {
        busy_ = false;
        return Progress::kFailed;
      }
    }
    if (index_ <= n) return Progress::kChecking;
    busy_ = false;
    return Progress::kPassed;
  }

  static Refusal check(const ControllerConfig<S>& cfg, const TrajectorySample<S>& s) noexcept {
    if (!within_workspace(cfg.workspace, s.q)) return Refusal::kOutOfWorkspace;
    const auto ik = model::inverse_kinematics(s.q);
    if (ik.status == model::KinStatus::kSingular) return Refusal::kNearSingularity;
    if (ik.status != model::KinStatus::kOk) return Refusal::kOutOfWorkspace;
    const auto jac = model::jacobians(ik.theta, s.q);
    if (std::min(jac.a_margin, jac.b_margin) < cfg.plan_singularity_margin)
      return Refusal::kNearSingularity;
    const Vec3<S> td = model::theta_rate(ik.theta, s.q, s.qdot);
    if (!td.allFinite() || td.cwiseAbs().maxCoeff() > cfg.supervisor.speed_limit)
      return Refusal::kTooFast;
    return Refusal::kNone;
  }

 private:
  Player motion_{};
  HostCommand<S> command_{};
  Refusal refusal_ = Refusal::kNone;
  int index_ = 0;
  bool busy_ = false;
};

}  // namespace hip::control
