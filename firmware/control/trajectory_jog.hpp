// firmware/control/trajectory_jog.hpp: jog, i.e. velocity setpoints from the host, either per
// platform axis (qdot of alpha, beta, gamma) or per motor (thetadot, mapped to qdot through the
// model's J at the current desired pose: qdot = J thetadot, paper eq. 7).
//
// The commanded rate ramps toward the setpoint with a bounded acceleration (so qddot is bounded
// and q, qdot continuous), and toward zero whenever the host's keepalive is stale: jog stops by
// itself, ramped, when the host goes away. q_d integrates qdot_d (trapezoidal); qddot_d is the
// ramp's rate of change in q-space. Near the workspace box the controller passes per-axis "stop
// here" flags (the remaining distance is shorter than the braking distance v^2 / 2a): those axes
// are ramped to zero rather than run into the limit.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "firmware/control/trajectory_sample.hpp"

namespace hip::control {

enum class JogFrame : std::uint8_t { kPlatform = 0, kMotor = 1 };

template <typename S>
struct JogLimits {
  S max_rate = S(1.0);           // rad/s, per axis (q-space for platform, theta-space for motor)
  S acceleration = S(4.0);       // rad/s^2 of the ramp
  S keepalive_timeout = S(0.2);  // s without a keepalive before the jog ramps itself to zero
  S boundary_margin = S(0.02);   // rad: jog stops this far inside the workspace limits, so
                                 // tracking error does not carry the measured pose across them
};

template <typename S>
class JogGenerator {
 public:
  // Starts jogging from the desired state `from` (its velocity is kept: no step).
  void start(const TrajectorySample<S>& from, JogFrame frame) noexcept {
    state_ = from;
    state_.qddot.setZero();
    frame_ = frame;
    rate_ = Vec3<S>::Zero();
    if (frame == JogFrame::kPlatform) rate_ = from.qdot;
  }

  JogFrame frame() const noexcept { return frame_; }
  const Vec3<S>& commanded_rate() const noexcept { return rate_; }
  bool at_rest() const noexcept { return rate_.cwiseAbs().maxCoeff() == S(0); }

  // One cycle. setpoint: the host's rate in the jog frame (clamped to max_rate); keepalive_ok:
  // the host's keepalive is fresh; stop_axis: per-axis braking request from the workspace check;
  // j: the model's qdot = J thetadot at the current desired pose (used in the motor frame only).
  const TrajectorySample<S>& step(const Vec3<S>& setpoint, bool keepalive_ok,
                                  const bool (&stop_axis)[3], const model::Mat3<S>& j,
                                  const JogLimits<S>& lim, S dt) noexcept {
    Vec3<S> target = Vec3<S>::Zero();
    if (keepalive_ok) {
      for (int i = 0; i < 3; ++i) {
        const S sp = std::isfinite(setpoint[i]) ? setpoint[i] : S(0);
        target[i] = std::clamp(sp, -lim.max_rate, lim.max_rate);
      }
    }
    for (int i = 0; i < 3; ++i) {
      if (stop_axis[i]) target[i] = S(0);
      const S dv = lim.acceleration * dt;
      rate_[i] += std::clamp(target[i] - rate_[i], -dv, dv);
    }
    const Vec3<S> qdot_new = frame_ == JogFrame::kPlatform ? rate_ : Vec3<S>(j * rate_);
    state_.qddot = dt > S(0) ? Vec3<S>((qdot_new - state_.qdot) / dt) : Vec3<S>::Zero();
    state_.q += (state_.qdot + qdot_new) * (dt / S(2));
    state_.qdot = qdot_new;
    return state_;
  }

  const TrajectorySample<S>& state() const noexcept { return state_; }

 private:
  TrajectorySample<S> state_{};
  Vec3<S> rate_ = Vec3<S>::Zero();
  JogFrame frame_ = JogFrame::kPlatform;
};

}  // namespace hip::control
