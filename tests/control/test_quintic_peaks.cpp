// tests/control/test_quintic_peaks.cpp: the exact peaks of a quintic segment (quintic_peaks.hpp)
// against sampling on many random segments, a limit broken between the samples of a sampled
// check caught, and the stop's bisection (trajectory_quintic.hpp) against the ladder scanned in
// order.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "firmware/control/trajectory_quintic.hpp"

namespace {

using hip::control::kMaxStretch;
using hip::control::kStopCandidates;
using hip::control::MotionLimits;
using hip::control::PlanStatus;
using hip::control::QuinticPeaks;
using hip::control::QuinticSearch;
using hip::control::QuinticSegment;
using Sample = hip::control::TrajectorySample<double>;
using V = hip::control::Vec3<double>;

// The peaks at n + 1 evenly spaced times, ends included (the planner's check was n = 256).
template <typename S>
QuinticPeaks<S> sampled_peaks(const QuinticSegment<S>& seg, int n) {
  QuinticPeaks<S> p;
  for (int k = 0; k <= n; ++k) {
    const auto s = seg.sample(seg.duration() * S(k) / S(n));
    p.velocity = std::max(p.velocity, s.qdot.cwiseAbs().maxCoeff());
    p.acceleration = std::max(p.acceleration, s.qddot.cwiseAbs().maxCoeff());
  }
  return p;
}

// The true peaks to rounding: per axis and quantity, the best of n + 1 samples refined by a
// golden-section search over the two intervals around it (|f| is unimodal there for n large).
QuinticPeaks<double> refined_peaks(const QuinticSegment<double>& seg, int n) {
  const double h = seg.duration() / n;
  auto value = [&](double t, int i, bool acc) {
    const auto s = seg.sample(t);
    return std::abs(acc ? s.qddot[i] : s.qdot[i]);
  };
  QuinticPeaks<double> p;
  for (int i = 0; i < 3; ++i) {
    for (bool acc : {false, true}) {
      int best = 0;
      for (int k = 1; k <= n; ++k)
        if (value(k * h, i, acc) > value(best * h, i, acc)) best = k;
      double l = std::max(0.0, (best - 1) * h), r = std::min(seg.duration(), (best + 1) * h);
      const double g = (std::sqrt(5.0) - 1) / 2;
      for (int it = 0; it < 80; ++it) {
        const double x1 = r - g * (r - l), x2 = l + g * (r - l);
        if (value(x1, i, acc) < value(x2, i, acc)) {
          l = x1;
        } else {
          r = x2;
        }
      }
      const double peak = std::max(value(best * h, i, acc), value(0.5 * (l + r), i, acc));
      (acc ? p.acceleration : p.velocity) = std::max(acc ? p.acceleration : p.velocity, peak);
    }
  }
  return p;
}

Sample random_state(std::mt19937& rng, double q, double v, double a) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Sample s;
  for (int i = 0; i < 3; ++i) {
    s.q[i] = q * u(rng);
    s.qdot[i] = v * u(rng);
    s.qddot[i] = a * u(rng);
  }
  return s;
}

// Over 2,000 random segments (any boundary states, 0.2-5 s): the exact peak is at least every
// sampled one (to rounding) and equals the refined scan's to 1e-9; the 257-sample check it
// replaces falls short of it on these segments; in float (the MCU's) the exact peak is at least
// the sampled one to float rounding (1e-5) and within 6e-5 of double's.
TEST(ControlQuinticPeaks, ExactPeakBoundsEverySampleAndIsTight) {
  std::mt19937 rng(20261217);
  std::uniform_real_distribution<double> dur(0.2, 5.0);
  double worst_257 = 0, worst_float = 0, worst_float_short = 0;
  for (int n = 0; n < 2000; ++n) {
    const Sample a = random_state(rng, 1.0, 2.0, 8.0), b = random_state(rng, 1.0, 2.0, 8.0);
    const double T = dur(rng);
    const QuinticSegment<double> seg(a, b, T);
    const QuinticPeaks<double> exact = seg.peaks();
    const QuinticPeaks<double> dense = refined_peaks(seg, 2000);
    const double tol_v = 1e-12 * (1 + dense.velocity), tol_a = 1e-12 * (1 + dense.acceleration);
    ASSERT_GE(exact.velocity, dense.velocity - tol_v) << n;
    ASSERT_GE(exact.acceleration, dense.acceleration - tol_a) << n;
    ASSERT_LE(exact.velocity, dense.velocity * (1 + 1e-9) + tol_v) << n;
    ASSERT_LE(exact.acceleration, dense.acceleration * (1 + 1e-9) + tol_a) << n;
    const QuinticPeaks<double> old = sampled_peaks(seg, 256);
    ASSERT_GE(exact.velocity, old.velocity - tol_v) << n;
    ASSERT_GE(exact.acceleration, old.acceleration - tol_a) << n;
    worst_257 = std::max(
        {worst_257, 1 - old.velocity / exact.velocity, 1 - old.acceleration / exact.acceleration});

    const QuinticSegment<float> segf(
        {a.q.cast<float>(), a.qdot.cast<float>(), a.qddot.cast<float>()},
        {b.q.cast<float>(), b.qdot.cast<float>(), b.qddot.cast<float>()}, float(T));
    const QuinticPeaks<float> f = segf.peaks();
    const auto f257 = sampled_peaks(segf, 256);
    worst_float_short = std::max({worst_float_short, 1 - double(f.velocity / f257.velocity),
                                  1 - double(f.acceleration / f257.acceleration)});
    worst_float = std::max({worst_float, std::abs(f.velocity / exact.velocity - 1),
                            std::abs(f.acceleration / exact.acceleration - 1)});
  }
  // The sampled check really was low somewhere (so the comparison above can fail).
  EXPECT_GT(worst_257, 1e-4);
  EXPECT_LT(worst_257, 3e-4);
  // The float segment's own rounding (its coefficients) dominates this.
  EXPECT_LT(worst_float, 6e-5);
  EXPECT_LT(worst_float_short, 1e-5);  // float rounding of qdot near its peak, some ulp
  std::printf(
      "quintic_peaks: worst 257-sample shortfall %.3g, float against double %.3g, "
      "float exact below float sampled %.3g\n",
      worst_257, worst_float, worst_float_short);
}

// A move of a given duration whose velocity peak lies between two of the 257 samples: with the
// limit between the sampled and the exact peak (headroom 1 %), the sampled check would accept
// it, the exact one refuses it.
TEST(ControlQuinticPeaks, LimitBrokenBetweenSamplesIsCaught) {
  std::mt19937 rng(7);
  int caught = 0;
  for (int n = 0; n < 2000 && caught < 20; ++n) {
    Sample from = random_state(rng, 0.5, 1.0, 4.0);
    const V target = random_state(rng, 0.5, 0, 0).q;
    const double T = 1.3;
    Sample to;
    to.q = target;
    const QuinticSegment<double> seg(from, to, T);
    const double exact = seg.peaks().velocity, old = sampled_peaks(seg, 256).velocity;
    if (!(old < exact * (1 - 1e-6))) continue;  // the peak is (nearly) on a sample
    MotionLimits<double> lim;
    lim.max_velocity = (0.5 * (old + exact)) / 0.99;
    lim.max_acceleration = 1e6;
    lim.min_duration = 0.2;
    ASSERT_LE(old, 0.99 * lim.max_velocity);  // the sampled check passes
    QuinticSegment<double> out;
    EXPECT_EQ(hip::control::plan_move_in(from, target, T, lim, out).status, PlanStatus::kTooShort);
    lim.max_velocity = exact / 0.99 * (1 + 1e-9);  // just above: accepted
    EXPECT_EQ(hip::control::plan_move_in(from, target, T, lim, out).status, PlanStatus::kOk);
    ++caught;
  }
  EXPECT_EQ(caught, 20);
}

// The reference: the ladder T0 1.05^k scanned in order, as a move's search does.
struct Scanned {
  PlanStatus status;
  double T;
};
Scanned scan_stop(const Sample& from, const MotionLimits<double>& lim) {
  auto end_at = [&](double T) {
    Sample to;
    to.q = from.q + from.qdot * (T / 2);
    return to;
  };
  const double d = (end_at(lim.min_duration).q - from.q).cwiseAbs().maxCoeff();
  double T = std::max({lim.min_duration, 1.875 * d / lim.max_velocity,
                       std::sqrt(5.7735 * d / lim.max_acceleration)});
  for (int k = 0; k < kMaxStretch; ++k, T *= 1.05) {
    const QuinticPeaks<double> p = QuinticSegment<double>(from, end_at(T), T).peaks();
    if (p.velocity <= 0.99 * lim.max_velocity && p.acceleration <= 0.99 * lim.max_acceleration)
      return {PlanStatus::kOk, T};
  }
  return {PlanStatus::kInfeasible, 0};
}

// Random moving states and limits, some infeasible (velocity at or near the limit, acceleration
// pushing on): the bisection gives the scan's status and exactly its duration, in at most
// kStopCandidates checks, and the stop meets the limits on a dense scan and ends at rest.
TEST(ControlQuinticPeaks, StopBisectionFindsTheFirstFeasibleRung) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> vlim(0.5, 3.0), alim(1.0, 20.0), frac(0.0, 1.1);
  int ok = 0, infeasible = 0, stretched = 0;
  for (int n = 0; n < 5000; ++n) {
    MotionLimits<double> lim;
    lim.max_velocity = vlim(rng);
    lim.max_acceleration = alim(rng);
    lim.min_duration = 0.2;
    const Sample from =
        random_state(rng, 1.0, frac(rng) * lim.max_velocity, frac(rng) * lim.max_acceleration);
    const Scanned ref = scan_stop(from, lim);
    QuinticSearch<double> search;
    search.start_shortest(from, Sample{}, true, lim);
    QuinticSegment<double> seg;
    const auto r = search.run(seg);
    ASSERT_EQ(r.status, ref.status) << n;
    ASSERT_LE(r.iterations, kStopCandidates) << n;
    if (r.status != PlanStatus::kOk) {
      ++infeasible;
      continue;
    }
    ++ok;
    ASSERT_EQ(seg.duration(), ref.T) << n;
    if (seg.duration() > lim.min_duration * 1.01) ++stretched;
    const QuinticPeaks<double> dense = sampled_peaks(seg, 5000);
    ASSERT_LE(dense.velocity, 0.99 * lim.max_velocity * (1 + 1e-12)) << n;
    ASSERT_LE(dense.acceleration, 0.99 * lim.max_acceleration * (1 + 1e-12)) << n;
    const auto end = seg.sample(seg.duration());
    ASSERT_LT(end.qdot.norm(), 1e-9) << n;
    ASSERT_LT(end.qddot.norm(), 1e-9) << n;
  }
  // Both outcomes and real stretching occur, so every branch of the bisection ran.
  EXPECT_GT(ok, 1000);
  EXPECT_GT(infeasible, 100);
  EXPECT_GT(stretched, 500);
}

}  // namespace
