// firmware/control/trajectory_quintic.hpp: minimum-jerk moves in q-space.
//
// A quintic per axis between boundary states (p, v, a) at t = 0 and t = T is the minimum-jerk
// path for those boundary conditions (Flash & Hogan 1985); with rest at both ends it is the
// classic 10 s^3 - 15 s^4 + 6 s^5 profile. Matching position, velocity AND acceleration at both
// ends is what lets the approach to the paper trajectory (eq. 36) join it with q, qdot and qddot
// continuous: eq. 36 starts moving (qdot(0) = (1, 0, 1) rad/s, qddot(0) = (0, -2, 0) rad/s^2),
// so an approach to rest would put a velocity step at the junction.
//
// Planning stretches T until the sampled peak |qdot| and |qddot| of every axis respect the
// limits. Peaks are found by sampling the quintic at kPeakSamples points (plus the ends) at plan
// time, outside the cycle; with 257 samples of a quintic the sampled peak is within 0.02 % of the
// true one, and the stretch keeps 1 % headroom. The loop is bounded (kMaxStretch iterations).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "firmware/control/trajectory_sample.hpp"

namespace hip::control {

// kTooShort: a move asked for a duration (plan_move_in) that the limits do not allow.
enum class PlanStatus : std::uint8_t { kOk = 0, kInfeasible = 1, kInvalidInput = 2, kTooShort = 3 };

template <typename S>
class QuinticSegment {
 public:
  QuinticSegment() = default;

  // The general boundary value problem over duration T > 0; T <= 0 gives rest at to.q.
  QuinticSegment(const TrajectorySample<S>& from, const TrajectorySample<S>& to, S T) noexcept
      : T_(T > S(0) ? T : S(0)) {
    if (!(T > S(0))) {
      for (int i = 0; i < 3; ++i) c_[0][i] = to.q[i];
      return;
    }
    const S T2 = T * T, T3 = T2 * T, T4 = T3 * T, T5 = T4 * T;
    for (int i = 0; i < 3; ++i) {
      const S p0 = from.q[i], v0 = from.qdot[i], a0 = from.qddot[i];
      const S p1 = to.q[i], v1 = to.qdot[i], a1 = to.qddot[i];
      const S h = p1 - p0 - v0 * T - S(0.5) * a0 * T2;
      const S hv = v1 - v0 - a0 * T;
      const S ha = a1 - a0;
      c_[0][i] = p0;
      c_[1][i] = v0;
      c_[2][i] = S(0.5) * a0;
      c_[3][i] = (S(10) * h - S(4) * hv * T + S(0.5) * ha * T2) / T3;
      c_[4][i] = (S(-15) * h + S(7) * hv * T - ha * T2) / T4;
      c_[5][i] = (S(6) * h - S(3) * hv * T + S(0.5) * ha * T2) / T5;
    }
  }

  S duration() const noexcept { return T_; }

  // t is clamped to [0, T]: the segment's end state is held (a planner ends at rest or hands over).
  TrajectorySample<S> sample(S t) const noexcept {
    t = std::clamp(t, S(0), T_);
    TrajectorySample<S> s;
    for (int i = 0; i < 3; ++i) {
      const S c0 = c_[0][i], c1 = c_[1][i], c2 = c_[2][i], c3 = c_[3][i], c4 = c_[4][i],
              c5 = c_[5][i];
      s.q[i] = c0 + t * (c1 + t * (c2 + t * (c3 + t * (c4 + t * c5))));
      s.qdot[i] = c1 + t * (S(2) * c2 + t * (S(3) * c3 + t * (S(4) * c4 + t * S(5) * c5)));
      s.qddot[i] = S(2) * c2 + t * (S(6) * c3 + t * (S(12) * c4 + t * S(20) * c5));
    }
    return s;
  }

  static constexpr int kPeakSamples = 256;

  // Largest |qdot| and |qddot| over all axes and the whole segment (sampled, see header).
  void peaks(S& vmax, S& amax) const noexcept {
    vmax = S(0);
    amax = S(0);
    for (int k = 0; k <= kPeakSamples; ++k) {
      const auto s = sample(T_ * S(k) / S(kPeakSamples));
      vmax = std::max(vmax, s.qdot.cwiseAbs().maxCoeff());
      amax = std::max(amax, s.qddot.cwiseAbs().maxCoeff());
    }
  }

 private:
  S T_ = S(0);
  S c_[6][3] = {};
};

struct QuinticPlanResult {
  PlanStatus status = PlanStatus::kInvalidInput;
  int iterations = 0;
};

inline constexpr int kMaxStretch = 60;

// The shortest T >= limits.min_duration (stretching by 5 % steps after a closed-form first
// guess) for which the quintic from -> to respects the limits. `to_at` lets the end state depend
// on T (the stop segment ends at p0 + v0 T / 2); it is called as to_at(T).
template <typename S, typename EndFn>
QuinticPlanResult plan_quintic(const TrajectorySample<S>& from, EndFn to_at,
                               const MotionLimits<S>& lim, QuinticSegment<S>& out) noexcept {
  QuinticPlanResult r;
  if (!(lim.max_velocity > S(0)) || !(lim.max_acceleration > S(0)) || !(lim.min_duration > S(0)))
    return r;
  const S headroom = S(0.99);
  // First guess: the rest-to-rest minimum-jerk peaks 1.875 d / T and 5.7735 d / T^2.
  const S d = (to_at(lim.min_duration).q - from.q).cwiseAbs().maxCoeff();
  S T = std::max({lim.min_duration, S(1.875) * d / lim.max_velocity,
                  std::sqrt(S(5.7735) * d / lim.max_acceleration)});
  for (r.iterations = 1; r.iterations <= kMaxStretch; ++r.iterations) {
    QuinticSegment<S> seg(from, to_at(T), T);
    S vp, ap;
    seg.peaks(vp, ap);
    if (vp <= headroom * lim.max_velocity && ap <= headroom * lim.max_acceleration) {
      out = seg;
      r.status = PlanStatus::kOk;
      return r;
    }
    T *= S(1.05);
  }
  r.status = PlanStatus::kInfeasible;
  return r;
}

// Point to point: from any state to rest at `target`.
template <typename S>
QuinticPlanResult plan_move(const TrajectorySample<S>& from, const Vec3<S>& target,
                            const MotionLimits<S>& lim, QuinticSegment<S>& out) noexcept {
  TrajectorySample<S> to;
  to.q = target;
  return plan_quintic(
      from, [&](S) { return to; }, lim, out);
}

// Point to point in exactly T seconds (the host's `move --time`): no stretching, so the move
// takes the time asked for or is refused (kTooShort) when T is below limits.min_duration or its
// sampled peaks break the limits (with the same 1 % headroom as the shortest plan, so every T at
// least as long as plan_move's rest-to-rest result is accepted).
template <typename S>
QuinticPlanResult plan_move_in(const TrajectorySample<S>& from, const Vec3<S>& target, S T,
                               const MotionLimits<S>& lim, QuinticSegment<S>& out) noexcept {
  QuinticPlanResult r;
  r.iterations = 1;
  if (!std::isfinite(T) || !(lim.max_velocity > S(0)) || !(lim.max_acceleration > S(0))) return r;
  if (!(T >= lim.min_duration)) {
    r.status = PlanStatus::kTooShort;
    return r;
  }
  TrajectorySample<S> to;
  to.q = target;
  const QuinticSegment<S> seg(from, to, T);
  S vp, ap;
  seg.peaks(vp, ap);
  const S headroom = S(0.99);
  if (!(vp <= headroom * lim.max_velocity) || !(ap <= headroom * lim.max_acceleration)) {
    r.status = PlanStatus::kTooShort;
    return r;
  }
  out = seg;
  r.status = PlanStatus::kOk;
  return r;
}

// Joining a moving trajectory: from any state to the state `to` (position, velocity, accel).
template <typename S>
QuinticPlanResult plan_join(const TrajectorySample<S>& from, const TrajectorySample<S>& to,
                            const MotionLimits<S>& lim, QuinticSegment<S>& out) noexcept {
  return plan_quintic(
      from, [&](S) { return to; }, lim, out);
}

// A smooth stop: from a moving state to rest at p0 + v0 T / 2 (the distance a symmetric
// deceleration covers), so the stop neither overshoots nor reverses.
template <typename S>
QuinticPlanResult plan_stop(const TrajectorySample<S>& from, const MotionLimits<S>& lim,
                            QuinticSegment<S>& out) noexcept {
  return plan_quintic(
      from,
      [&](S T) {
        TrajectorySample<S> to;
        to.q = from.q + from.qdot * (T / S(2));
        return to;
      },
      lim, out);
}

}  // namespace hip::control
