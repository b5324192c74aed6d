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

  static constexpr int kPeakSamples = 256;  // per candidate T (QuinticSearch)

 private:
  S T_ = S(0);
  S c_[6][3] = {};
};

struct QuinticPlanResult {
  PlanStatus status = PlanStatus::kInvalidInput;
  int iterations = 0;
};

inline constexpr int kMaxStretch = 60;

// The planning of one quintic as a search that can be resumed: advance(budget) evaluates at most
// `budget` of the peak samples (QuinticSegment::sample, kPeakSamples + 1 per candidate T), so a
// caller can spread a plan over control cycles with a bounded cost in each (the controller does,
// motion_planner.hpp) or run it to the end at once (plan_quintic below). Both give the same
// segment: the samples are the same operations in the same order.
//   start_shortest: the shortest T >= limits.min_duration (a closed-form first guess, then 5 %
//                   stretches, at most kMaxStretch candidates) whose sampled peaks respect the
//                   limits with 1 % headroom; the end state is `to`, or with `stop` the rest
//                   point p0 + v0 T / 2 of a symmetric deceleration (it depends on T);
//   start_exact:    exactly T (no stretch): kTooShort below limits.min_duration or when the
//                   peaks break the limits.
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
    T_ = std::max({lim.min_duration, S(1.875) * d / lim.max_velocity,
                   std::sqrt(S(5.7735) * d / lim.max_acceleration)});
    candidate(1);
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
    T_ = T;
    candidate(1);
  }

  // Evaluates up to `budget` peak samples; returns how many it used.
  int advance(int budget) noexcept {
    int used = 0;
    while (running_ && used < budget) {
      const auto smp = seg_.sample(seg_.duration() * S(k_) / S(QuinticSegment<S>::kPeakSamples));
      vmax_ = std::max(vmax_, smp.qdot.cwiseAbs().maxCoeff());
      amax_ = std::max(amax_, smp.qddot.cwiseAbs().maxCoeff());
      ++used;
      if (++k_ <= QuinticSegment<S>::kPeakSamples) continue;
      const S headroom = S(0.99);
      const bool ok =
          vmax_ <= headroom * lim_.max_velocity && amax_ <= headroom * lim_.max_acceleration;
      if (ok) {
        finish(PlanStatus::kOk);
      } else if (exact_) {
        finish(PlanStatus::kTooShort);
      } else if (result_.iterations == kMaxStretch) {
        finish(PlanStatus::kInfeasible);
      } else {
        T_ *= S(1.05);
        candidate(result_.iterations + 1);
      }
    }
    return used;
  }

  // The whole search at once.
  QuinticPlanResult run(QuinticSegment<S>& out) noexcept {
    while (running_) advance(QuinticSegment<S>::kPeakSamples + 1);
    if (result_.status == PlanStatus::kOk) out = seg_;
    return result_;
  }

 private:
  void begin(const TrajectorySample<S>& from, const TrajectorySample<S>& to, bool stop,
             const MotionLimits<S>& lim, bool exact) noexcept {
    from_ = from;
    to_ = to;
    stop_ = stop;
    lim_ = lim;
    exact_ = exact;
    running_ = false;
    result_ = QuinticPlanResult{};
  }

  TrajectorySample<S> end_at(S T) const noexcept {
    if (!stop_) return to_;
    TrajectorySample<S> to;
    to.q = from_.q + from_.qdot * (T / S(2));
    return to;
  }

  void candidate(int iteration) noexcept {
    result_.iterations = iteration;
    seg_ = QuinticSegment<S>(from_, end_at(T_), T_);
    k_ = 0;
    vmax_ = S(0);
    amax_ = S(0);
    running_ = true;
  }

  void finish(PlanStatus st) noexcept {
    result_.status = st;
    running_ = false;
  }

  TrajectorySample<S> from_{}, to_{};
  MotionLimits<S> lim_{};
  QuinticSegment<S> seg_{};
  QuinticPlanResult result_{};
  S T_ = S(0), vmax_ = S(0), amax_ = S(0);
  int k_ = 0;
  bool stop_ = false, exact_ = false, running_ = false;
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
// sampled peaks break the limits (with the same 1 % headroom as the shortest plan, so every T at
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
