// firmware/control/trajectory_quintic.hpp: minimum-jerk moves in q-space.
//
// A quintic per axis between boundary states (p, v, a) at t = 0 and t = T is the minimum-jerk
// path for those boundary conditions (Flash & Hogan 1985); with rest at both ends it is the
// classic 10 s^3 - 15 s^4 + 6 s^5 profile. Matching position, velocity AND acceleration at both
// ends is what lets the approach to the paper trajectory (eq. 36) join it with q, qdot and qddot
// continuous: eq. 36 starts moving (qdot(0) = (1, 0, 1) rad/s, qddot(0) = (0, -2, 0) rad/s^2),
// so an approach to rest would put a velocity step at the junction.
//
// Planning stretches T until the peak |qdot| and |qddot| of every axis respect the limits with
// 1 % headroom. The peaks are exact (quintic_peaks.hpp: the roots of the acceleration cubic and
// the jerk quadratic), so a limit cannot be broken between samples, and each candidate T costs a
// fixed number of operations. The candidates are T0 1.05^k, k < kMaxStretch; a stop's (the
// bisection below) takes at most kStopCandidates of them.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "firmware/control/quintic_peaks.hpp"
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

  // The exact peaks over [0, T] (quintic_peaks.hpp), the max over the axes.
  QuinticPeaks<S> peaks() const noexcept {
    QuinticPeaks<S> p;
    for (int i = 0; i < 3; ++i) {
      const S c[6] = {c_[0][i], c_[1][i], c_[2][i], c_[3][i], c_[4][i], c_[5][i]};
      const QuinticPeaks<S> a = quintic_axis_peaks(c, T_);
      p.velocity = std::max(p.velocity, a.velocity);
      p.acceleration = std::max(p.acceleration, a.acceleration);
    }
    return p;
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
// A stop's bisection over the kMaxStretch candidates: ceil(log2(kMaxStretch + 1)) peak checks.
inline constexpr int kStopCandidates = 6;
static_assert((1 << kStopCandidates) > kMaxStretch, "the stop's bisection needs more steps");

// The planning of one quintic as a search that can be resumed: advance(budget) checks the peaks
// of at most `budget` candidate durations (one segment construction and QuinticSegment::peaks()
// each, a fixed cost), so a caller can spread a plan over control cycles with a bounded cost in
// each (the controller does, motion_planner.hpp) or run it to the end at once (plan_move and
// the others below). Both give the same segment: the checks are the same operations in the same
// order.
//   start_shortest: the shortest T in the ladder T0 1.05^k, k < kMaxStretch, from a closed-form
//                   first guess T0 >= limits.min_duration, whose peaks respect the limits with
//                   1 % headroom; the end state is `to`, or with `stop` the rest point
//                   p0 + v0 T / 2 of a symmetric deceleration (it depends on T);
//   start_exact:    exactly T (no stretch): kTooShort below limits.min_duration or when the
//                   peaks break the limits.
// A move or an approach tries the ladder in order (at most kMaxStretch checks). A stop bisects
// it (at most kStopCandidates checks) and finds the same T: in normalised time s = t / T a stop
// from (v0, a0) has, per axis,
//   qdot  = v0 (1 - 3 s^2 + 2 s^3) + a0 T (s - 4.5 s^2 + 6 s^3 - 2.5 s^4),
//   qddot = (v0 / T) (6 s^2 - 6 s) + a0 (1 - 9 s + 18 s^2 - 10 s^3).
// The peak |qddot| is convex in 1 / T (a max of |affine|) and never below its value |a0| at
// 1 / T = 0 (s = 0 gives |a0| for every T, and |1 - 9 s + ...| <= 1 on [0, 1]), so it does not
// grow with T; the peak |qdot| is convex in T and never below its value |v0| at T = 0, so it
// does not shrink. The candidates meeting the acceleration limit are therefore a tail of the
// ladder, those meeting the velocity limit a head: the first feasible candidate is the first
// meeting the acceleration limit, if that one meets the velocity limit, and none otherwise.
template <typename S>
class QuinticSearch {
 public:
  bool running() const noexcept { return running_; }
  const QuinticPlanResult& result() const noexcept { return result_; }  // once !running()
  const QuinticSegment<S>& segment() const noexcept { return seg_; }    // when result is kOk

  void start_shortest(const TrajectorySample<S>& from, const TrajectorySample<S>& to, bool stop,
                      const MotionLimits<S>& lim) noexcept {
    begin(from, to, stop, lim, false);
    if (!(lim.max_velocity > S(0)) || !(lim.max_acceleration > S(0)) || !(lim.min_duration > S(0)))
      return;
    // First guess: the rest-to-rest minimum-jerk peaks 1.875 d / T and 5.7735 d / T^2.
    const S d = (end_at(lim.min_duration).q - from.q).cwiseAbs().maxCoeff();
    T0_ = std::max({lim.min_duration, S(1.875) * d / lim.max_velocity,
                    std::sqrt(S(5.7735) * d / lim.max_acceleration)});
    T_ = T0_;
    running_ = true;
  }

  void start_exact(const TrajectorySample<S>& from, const TrajectorySample<S>& to, S T,
                   const MotionLimits<S>& lim) noexcept {
    begin(from, to, false, lim, true);
    result_.iterations = 1;
    if (!std::isfinite(T) || !(lim.max_velocity > S(0)) || !(lim.max_acceleration > S(0))) return;
    if (!(T >= lim.min_duration)) {
      result_.status = PlanStatus::kTooShort;
      return;
    }
    result_.iterations = 0;
    T0_ = T_ = T;
    running_ = true;
  }

  // Checks up to `budget` candidates; returns how many it checked.
  int advance(int budget) noexcept {
    int used = 0;
    for (; running_ && used < budget; ++used) {
      if (stop_) {
        bisect();
      } else {
        scan();
      }
    }
    return used;
  }

  // The whole search at once.
  QuinticPlanResult run(QuinticSegment<S>& out) noexcept {
    while (running_) advance(kMaxStretch);
    if (result_.status == PlanStatus::kOk) out = seg_;
    return result_;
  }

 private:
  struct Check {
    bool velocity_ok, acceleration_ok;
  };

  void begin(const TrajectorySample<S>& from, const TrajectorySample<S>& to, bool stop,
             const MotionLimits<S>& lim, bool exact) noexcept {
    from_ = from;
    to_ = to;
    stop_ = stop;
    lim_ = lim;
    exact_ = exact;
    running_ = false;
    result_ = QuinticPlanResult{};
    k_ = 0;
    lo_ = 0;
    hi_ = kMaxStretch;
    hi_velocity_ok_ = false;
  }

  TrajectorySample<S> end_at(S T) const noexcept {
    if (!stop_) return to_;
    TrajectorySample<S> to;
    to.q = from_.q + from_.qdot * (T / S(2));
    return to;
  }

  // The candidate T into seg_ and its peaks against the limits.
  Check check(S T) noexcept {
    ++result_.iterations;
    seg_ = QuinticSegment<S>(from_, end_at(T), T);
    const QuinticPeaks<S> p = seg_.peaks();
    const S headroom = S(0.99);
    return {p.velocity <= headroom * lim_.max_velocity,
            p.acceleration <= headroom * lim_.max_acceleration};
  }

  // The k-th rung of the ladder, by the same multiplications as the scan's.
  S rung(int k) const noexcept {
    S T = T0_;
    for (int i = 0; i < k; ++i) T *= S(1.05);
    return T;
  }

  void scan() noexcept {
    const Check c = check(T_);
    if (c.velocity_ok && c.acceleration_ok) {
      finish(PlanStatus::kOk);
    } else if (exact_) {
      finish(PlanStatus::kTooShort);
    } else if (++k_ == kMaxStretch) {
      finish(PlanStatus::kInfeasible);
    } else {
      T_ *= S(1.05);
    }
  }

  // One bisection step for the first rung in [lo_, hi_) meeting the acceleration limit (hi_ =
  // kMaxStretch: none found yet).
  void bisect() noexcept {
    const int mid = (lo_ + hi_) / 2;
    const S T = rung(mid);
    const Check c = check(T);
    if (c.acceleration_ok) {
      hi_ = mid;
      T_ = T;
      hi_velocity_ok_ = c.velocity_ok;
    } else {
      lo_ = mid + 1;
    }
    if (lo_ < hi_) return;
    if (hi_ == kMaxStretch || !hi_velocity_ok_) {
      finish(PlanStatus::kInfeasible);
      return;
    }
    if (seg_.duration() != T_) seg_ = QuinticSegment<S>(from_, end_at(T_), T_);
    finish(PlanStatus::kOk);
  }

  void finish(PlanStatus st) noexcept {
    result_.status = st;
    running_ = false;
  }

  TrajectorySample<S> from_{}, to_{};
  MotionLimits<S> lim_{};
  QuinticSegment<S> seg_{};
  QuinticPlanResult result_{};
  S T0_ = S(0), T_ = S(0);
  int k_ = 0, lo_ = 0, hi_ = kMaxStretch;
  bool stop_ = false, exact_ = false, running_ = false, hi_velocity_ok_ = false;
};

// Point to point: from any state to rest at `target`.
template <typename S>
QuinticPlanResult plan_move(const TrajectorySample<S>& from, const Vec3<S>& target,
                            const MotionLimits<S>& lim, QuinticSegment<S>& out) noexcept {
  TrajectorySample<S> to;
  to.q = target;
  QuinticSearch<S> search;
  search.start_shortest(from, to, false, lim);
  return search.run(out);
}

// Point to point in exactly T seconds (the host's `move --time`): no stretching, so the move
// takes the time asked for or is refused (kTooShort) when T is below limits.min_duration or its
// peaks break the limits (with the same 1 % headroom as the shortest plan, so every T at
// least as long as plan_move's rest-to-rest result is accepted).
template <typename S>
QuinticPlanResult plan_move_in(const TrajectorySample<S>& from, const Vec3<S>& target, S T,
                               const MotionLimits<S>& lim, QuinticSegment<S>& out) noexcept {
  TrajectorySample<S> to;
  to.q = target;
  QuinticSearch<S> search;
  search.start_exact(from, to, T, lim);
  return search.run(out);
}

// Joining a moving trajectory: from any state to the state `to` (position, velocity, accel).
template <typename S>
QuinticPlanResult plan_join(const TrajectorySample<S>& from, const TrajectorySample<S>& to,
                            const MotionLimits<S>& lim, QuinticSegment<S>& out) noexcept {
  QuinticSearch<S> search;
  search.start_shortest(from, to, false, lim);
  return search.run(out);
}

// A smooth stop: from a moving state to rest at p0 + v0 T / 2 (the distance a symmetric
// deceleration covers), so the stop neither overshoots nor reverses.
template <typename S>
QuinticPlanResult plan_stop(const TrajectorySample<S>& from, const MotionLimits<S>& lim,
                            QuinticSegment<S>& out) noexcept {
  QuinticSearch<S> search;
  search.start_shortest(from, TrajectorySample<S>{}, true, lim);
  return search.run(out);
}

}  // namespace hip::control
