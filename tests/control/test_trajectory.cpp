// tests/control/test_trajectory.cpp: the q-space trajectories: eq. 36 values, the approach
// junction (q, qdot, qddot continuous), minimum-jerk limits, the table spline, jog ramps.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string_view>
#include <vector>

#include "firmware/control/trajectory_jog.hpp"
#include "firmware/control/trajectory_paper.hpp"
#include "firmware/control/trajectory_player.hpp"
#include "firmware/control/trajectory_quintic.hpp"
#include "firmware/control/trajectory_table.hpp"

namespace hip::control {
namespace {

using V = Vec3<double>;
using Sample = TrajectorySample<double>;

TEST(ControlTrajectory, PaperEq36Values) {
  // Eq. 36 simplifies to alpha = gamma = sin(2t)/2, beta = cos(2t)/2.
  for (double t : {0.0, 0.3, 1.0, 2.5, 4.0, 7.9, 8.0}) {
    const Sample s = paper_trajectory(t);
    EXPECT_NEAR(s.q[0], std::sin(2 * t) / 2, 1e-12);
    EXPECT_NEAR(s.q[1], std::cos(2 * t) / 2, 1e-12);
    EXPECT_NEAR(s.q[2], std::sin(2 * t) / 2, 1e-12);
    EXPECT_NEAR(s.qdot[0], std::cos(2 * t), 1e-12);
    EXPECT_NEAR(s.qdot[1], -std::sin(2 * t), 1e-12);
    EXPECT_NEAR(s.qddot[0], -2 * std::sin(2 * t), 1e-12);
    EXPECT_NEAR(s.qddot[1], -2 * std::cos(2 * t), 1e-12);
  }
  const Sample s0 = paper_trajectory(0.0);
  EXPECT_NEAR(s0.q[1], 0.5, 1e-15);  // starts at beta = 0.5 rad, not at home
  // Derivatives are consistent with finite differences.
  const double h = 1e-6, t = 1.234;
  const V fd_v = (paper_trajectory(t + h).q - paper_trajectory(t - h).q) / (2 * h);
  const V fd_a = (paper_trajectory(t + h).qdot - paper_trajectory(t - h).qdot) / (2 * h);
  EXPECT_LT((fd_v - paper_trajectory(t).qdot).norm(), 1e-8);
  EXPECT_LT((fd_a - paper_trajectory(t).qddot).norm(), 1e-8);
}

// The MCU's float form (one sin_cos of 2t) against the printed form in double.
TEST(ControlTrajectory, PaperEq36FloatAgreesWithDouble) {
  float worst = 0.0f;
  for (int k = 0; k <= 8000; ++k) {
    const float t = 0.001f * static_cast<float>(k);
    const TrajectorySample<float> f = paper_trajectory(t);
    const Sample d = paper_trajectory(static_cast<double>(t));
    for (int i = 0; i < 3; ++i) {
      worst =
          std::max({worst, std::abs(f.q[i] - float(d.q[i])), std::abs(f.qdot[i] - float(d.qdot[i])),
                    std::abs(f.qddot[i] - float(d.qddot[i])) / 2.0f});
    }
  }
  EXPECT_LT(worst, 1.0e-6f);
}

TEST(ControlTrajectory, QuinticMatchesBoundaryStates) {
  Sample a, b;
  a.q = V(0.1, -0.2, 0.3);
  a.qdot = V(0.5, 0, -0.2);
  a.qddot = V(0, 1, 0);
  b.q = V(-0.4, 0.5, 0);
  b.qdot = V(1, 0, 1);
  b.qddot = V(0, -2, 0);
  const QuinticSegment<double> seg(a, b, 1.7);
  const Sample s0 = seg.sample(0), s1 = seg.sample(1.7);
  EXPECT_LT((s0.q - a.q).norm(), 1e-12);
  EXPECT_LT((s0.qdot - a.qdot).norm(), 1e-12);
  EXPECT_LT((s0.qddot - a.qddot).norm(), 1e-12);
  EXPECT_LT((s1.q - b.q).norm(), 1e-12);
  EXPECT_LT((s1.qdot - b.qdot).norm(), 1e-12);
  EXPECT_LT((s1.qddot - b.qddot).norm(), 1e-11);
}

// Largest step of q, qdot, qddot between consecutive 1 ms samples across the whole motion.
struct Steps {
  double q = 0, qd = 0, qdd = 0, qdd_abs = 0, qd_abs = 0;
};
template <typename P>
Steps scan(const P& p, double t_end, double dt = 1e-3) {
  Steps st;
  auto prev = p.sample(0).s;
  for (double t = dt; t <= t_end; t += dt) {
    const auto s = p.sample(t).s;
    st.q = std::max(st.q, (s.q - prev.q).cwiseAbs().maxCoeff());
    st.qd = std::max(st.qd, (s.qdot - prev.qdot).cwiseAbs().maxCoeff());
    st.qdd = std::max(st.qdd, (s.qddot - prev.qddot).cwiseAbs().maxCoeff());
    st.qdd_abs = std::max(st.qdd_abs, s.qddot.cwiseAbs().maxCoeff());
    st.qd_abs = std::max(st.qd_abs, s.qdot.cwiseAbs().maxCoeff());
    prev = s;
  }
  return st;
}

TEST(ControlTrajectory, PaperApproachJunctionIsContinuous) {
  TrajectoryPlayer<double, 16> p;
  Sample home;  // at rest at q = 0
  MotionLimits<double> lim;
  lim.max_velocity = 1.5;
  lim.max_acceleration = 4.0;
  ASSERT_EQ(p.plan_paper(home, lim, 0.0), PlanStatus::kOk);
  const double ta = p.approach_duration();
  ASSERT_GT(ta, 0.2);
  // At the junction the approach's end state equals eq. 36 at t = 0, all three quantities.
  const auto before = p.sample(ta - 1e-9), after = p.sample(ta + 1e-9);
  EXPECT_EQ(before.phase, MotionPhase::kApproach);
  EXPECT_EQ(after.phase, MotionPhase::kMain);
  const Sample e36 = paper_trajectory(0.0);
  EXPECT_LT((before.s.q - e36.q).norm(), 1e-6);
  EXPECT_LT((before.s.qdot - e36.qdot).norm(), 1e-6);
  EXPECT_LT((before.s.qddot - e36.qddot).norm(), 1e-5);
  // And across the whole motion (approach, eq. 36, stop) nothing jumps between 1 ms samples:
  // |dq| <= vmax dt, |dqdot| <= amax dt, and qddot changes by at most jerk * dt.
  const Steps st = scan(p, p.total_duration() + 0.5);
  EXPECT_LE(st.q, 1.5e-3 * 1.0001);
  EXPECT_LE(st.qd, 4.0e-3 * 1.0001);
  EXPECT_LT(st.qdd, 0.1);  // bounded jerk: < 100 rad/s^3
  EXPECT_LE(st.qdd_abs, 4.0);
  EXPECT_LE(st.qd_abs, 1.5);
  // Ends at rest.
  const auto end = p.sample(p.total_duration() + 1.0);
  EXPECT_EQ(end.phase, MotionPhase::kDone);
  EXPECT_LT(end.s.qdot.norm(), 1e-9);
  EXPECT_LT(end.s.qddot.norm(), 1e-9);
  // The main part is eq. 36 exactly, shifted by the approach.
  const auto mid = p.sample(ta + 3.0);
  EXPECT_EQ(mid.phase, MotionPhase::kMain);
  EXPECT_LT((mid.s.q - paper_trajectory(3.0).q).norm(), 1e-9);
}

TEST(ControlTrajectory, MinJerkRespectsLimitsAndStretches) {
  Sample from;
  const V target(0.6, -0.4, 0.2);
  for (double vmax : {0.2, 1.0, 3.0}) {
    for (double amax : {0.5, 4.0, 20.0}) {
      MotionLimits<double> lim{vmax, amax, 0.1};
      QuinticSegment<double> seg;
      ASSERT_EQ(plan_move(from, target, lim, seg).status, PlanStatus::kOk);
      double vp = 0, ap = 0;
      for (int k = 0; k <= 5000; ++k) {  // denser than the planner's own sampling
        const auto s = seg.sample(seg.duration() * k / 5000.0);
        vp = std::max(vp, s.qdot.cwiseAbs().maxCoeff());
        ap = std::max(ap, s.qddot.cwiseAbs().maxCoeff());
      }
      EXPECT_LE(vp, vmax) << vmax << " " << amax;
      EXPECT_LE(ap, amax) << vmax << " " << amax;
      // Stretched no more than needed: one limit is nearly active (within the 5 % steps).
      EXPECT_TRUE(vp > 0.9 * vmax || ap > 0.85 * amax || seg.duration() <= 0.1 + 1e-12);
      EXPECT_LT((seg.sample(seg.duration()).q - target).norm(), 1e-12);
    }
  }
  // Rest-to-rest closed form: T = 1.875 d / v when velocity-bound.
  MotionLimits<double> lim{0.5, 100.0, 0.1};
  QuinticSegment<double> seg;
  Sample a;
  ASSERT_EQ(plan_move(a, V(1.0, 0, 0), lim, seg).status, PlanStatus::kOk);
  EXPECT_NEAR(seg.duration(), 1.875 / 0.5, 0.2);
}

TEST(ControlTrajectory, JoinInfeasibleWhenLimitBelowJunctionSpeed) {
  TrajectoryPlayer<double, 16> p;
  Sample home;
  MotionLimits<double> lim{0.8, 4.0, 0.2};  // eq. 36 starts at 1 rad/s
  EXPECT_EQ(p.plan_paper(home, lim, 0.0), PlanStatus::kInfeasible);
  EXPECT_FALSE(p.active());
}

TEST(ControlTrajectory, StopAtIsSmoothAndEndsAtRest) {
  TrajectoryPlayer<double, 16> p;
  Sample home;
  MotionLimits<double> lim{1.5, 4.0, 0.2};
  ASSERT_EQ(p.plan_paper(home, lim, 10.0), PlanStatus::kOk);
  const double t_stop = 10.0 + p.approach_duration() + 1.3;
  const auto at = p.sample(t_stop);
  ASSERT_EQ(p.stop_at(t_stop, lim), PlanStatus::kOk);
  const auto right = p.sample(t_stop + 1e-9);
  EXPECT_EQ(right.phase, MotionPhase::kStop);
  EXPECT_LT((right.s.q - at.s.q).norm(), 1e-6);
  EXPECT_LT((right.s.qdot - at.s.qdot).norm(), 1e-6);
  EXPECT_LT((right.s.qddot - at.s.qddot).norm(), 1e-5);
  const auto end = p.sample(t_stop + p.stop_duration() + 0.01);
  EXPECT_EQ(end.phase, MotionPhase::kDone);
  EXPECT_LT(end.s.qdot.norm(), 1e-12);
}

TEST(ControlTrajectory, MoveEndsAtTarget) {
  TrajectoryPlayer<double, 16> p;
  Sample from;
  from.q = V(0.1, 0.1, 0.1);
  MotionLimits<double> lim{1.0, 3.0, 0.2};
  ASSERT_EQ(p.plan_move(from, V(-0.2, 0.3, 0), lim, 0.0), PlanStatus::kOk);
  const auto end = p.sample(p.total_duration() + 0.1);
  EXPECT_EQ(end.phase, MotionPhase::kDone);
  EXPECT_LT((end.s.q - V(-0.2, 0.3, 0)).norm(), 1e-12);
  EXPECT_TRUE(end.s.qdot.allFinite());
  EXPECT_LT(end.s.qdot.norm(), 1e-12);
}

TEST(ControlTrajectory, TableSplineInterpolatesSmoothly) {
  // A table sampled from a known smooth function at 50 ms: the spline reproduces it closely and
  // hits the knots exactly.
  TableTrajectory<double, 256> tab;
  tab.begin();
  for (int k = 0; k <= 100; ++k) {
    const double t = 0.05 * k;
    tab.push(t + 2.0, V(0.3 * std::sin(t), 0.2 * std::cos(1.5 * t), 0.1 * t));
  }
  ASSERT_EQ(tab.finish().status, TableStatus::kOk);
  EXPECT_NEAR(tab.duration(), 5.0, 1e-12);  // times are re-based to the first row
  for (int k = 0; k <= 100; ++k) {
    const auto s = tab.sample(0.05 * k);
    EXPECT_NEAR(s.q[0], 0.3 * std::sin(0.05 * k), 1e-12);
  }
  for (double t = 0.5; t < 4.5; t += 0.0137) {  // interior (natural end conditions aside)
    const auto s = tab.sample(t);
    EXPECT_NEAR(s.q[0], 0.3 * std::sin(t), 2e-6);
    EXPECT_NEAR(s.qdot[0], 0.3 * std::cos(t), 1e-4);
    EXPECT_NEAR(s.qddot[0], -0.3 * std::sin(t), 5e-3);
    EXPECT_NEAR(s.qdot[2], 0.1, 1e-6);
  }
  // C2: no jumps in qddot at knots.
  const auto l = tab.sample(1.0 - 1e-9), r = tab.sample(1.0 + 1e-9);
  EXPECT_LT((l.qddot - r.qddot).norm(), 1e-6);
  EXPECT_LT((l.qdot - r.qdot).norm(), 1e-8);
}

// The build spread over calls of a bounded number of rows (the node's upload, one call per cycle)
// gives the bits of the whole build at once and of the natural spline written out here (the
// Thomas sweep over the re-based times), takes at most ceil(3 n / rows) calls, and names a bad
// row found late in the table.
TEST(ControlTrajectory, TableBuiltInBoundedStepsGivesTheSameBits) {
  constexpr std::size_t kN = 1024;
  auto fill = [](TableTrajectory<double, kN>& tab) {
    tab.begin();
    for (std::size_t k = 0; k < kN; ++k) {
      const double t = 0.01 * double(k) + 3.0;
      tab.push(t, V(0.3 * std::sin(t), 0.2 * std::cos(1.7 * t), 0.05 * t * t));
    }
  };
  TableTrajectory<double, kN> whole, stepped;
  fill(whole);
  ASSERT_EQ(whole.finish().status, TableStatus::kOk);
  fill(stepped);
  ASSERT_EQ(stepped.start_build().status, TableStatus::kOk);
  int calls = 0;
  while (stepped.building()) {
    EXPECT_FALSE(stepped.loaded());
    ASSERT_EQ(stepped.build(64).status, TableStatus::kOk);
    ++calls;
  }
  EXPECT_EQ(calls, int((3 * kN - 4 + 63) / 64));  // check n rows, sweep and substitute n - 2
  EXPECT_LE(calls, int((3 * kN + 63) / 64));
  ASSERT_TRUE(stepped.loaded());
  // The reference: re-based times, the forward sweep, the back substitution.
  std::vector<double> t(kN), c(kN, 0.0);
  std::vector<V> q(kN), m(kN, V::Zero());
  for (std::size_t k = 0; k < kN; ++k) {
    const double tk = 0.01 * double(k) + 3.0;
    t[k] = tk - 3.0;
    q[k] = V(0.3 * std::sin(tk), 0.2 * std::cos(1.7 * tk), 0.05 * tk * tk);
  }
  for (std::size_t k = 1; k + 1 < kN; ++k) {
    const double h0 = t[k] - t[k - 1], h1 = t[k + 1] - t[k];
    const V rhs = 6.0 * ((q[k + 1] - q[k]) / h1 - (q[k] - q[k - 1]) / h0);
    const double diag = 2.0 * (h0 + h1) - h0 * c[k - 1];
    c[k] = h1 / diag;
    m[k] = (rhs - h0 * m[k - 1]) / diag;
  }
  for (std::size_t k = kN - 2; k >= 1; --k) m[k] -= c[k] * m[k + 1];
  for (std::size_t k = 0; k + 1 < kN; k += 7) {
    const double tm = 0.5 * (t[k] + t[k + 1]);
    const double h = t[k + 1] - t[k], a = (t[k + 1] - tm) / h, b = (tm - t[k]) / h;
    const V ref = a * q[k] + b * q[k + 1] +
                  ((a * a * a - a) * m[k] + (b * b * b - b) * m[k + 1]) * (h * h / 6.0);
    const auto sw = whole.sample(tm), ss = stepped.sample(tm);
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(ss.q[i], sw.q[i]) << "row " << k;
      EXPECT_EQ(ss.qddot[i], sw.qddot[i]) << "row " << k;
      EXPECT_EQ(ss.q[i], ref[i]) << "row " << k;
    }
  }
  // A time that does not increase at row 900 is found by the check pass and named.
  stepped.begin();
  for (std::size_t k = 0; k < kN; ++k) stepped.push(k == 899 ? 0.0 : 0.01 * double(k), V::Zero());
  ASSERT_EQ(stepped.start_build().status, TableStatus::kOk);
  TableLoadResult r;
  while (stepped.building()) r = stepped.build(64);
  EXPECT_EQ(r.status, TableStatus::kTimeNotIncreasing);
  EXPECT_EQ(r.line, 900u);
  EXPECT_FALSE(stepped.loaded());
}

TEST(ControlTrajectory, TableParseAndErrors) {
  TableTrajectory<double, 8> tab;
  constexpr std::string_view ok =
      "t,alpha,beta,gamma\n"
      "0, 0, 0, 0\n"
      "# comment\n"
      "0.5\t0.1 0.05 -0.02\n"
      "1.0, 0.2, 0.1, -0.04  # trailing comment\r\n";
  auto r = parse_table_text(ok, tab);
  ASSERT_EQ(r.status, TableStatus::kOk) << table_status_name(r.status) << " line " << r.line;
  EXPECT_EQ(tab.size(), 3u);
  EXPECT_NEAR(tab.sample(1.0).q[1], 0.1, 1e-12);

  r = parse_table_text("0 0 0 0\n1 0 x 0\n", tab);
  EXPECT_EQ(r.status, TableStatus::kBadNumber);
  EXPECT_EQ(r.line, 2u);
  EXPECT_FALSE(tab.loaded());
  r = parse_table_text("0 0 0 0\n1 0 0\n", tab);
  EXPECT_EQ(r.status, TableStatus::kBadNumber);
  r = parse_table_text("0 0 0 0\n1 0 0 0\n0.5 0 0 0\n", tab);
  EXPECT_EQ(r.status, TableStatus::kTimeNotIncreasing);
  EXPECT_EQ(r.line, 3u);
  r = parse_table_text("0 0 0 0\n", tab);
  EXPECT_EQ(r.status, TableStatus::kTooFewRows);
  r = parse_table_text("0 0 0 0\n1 0 nan 0\n", tab);
  EXPECT_EQ(r.status, TableStatus::kNotFinite);
  r = parse_table_text(
      "0 0 0 0\n1 0 0 0\n2 0 0 0\n3 0 0 0\n4 0 0 0\n5 0 0 0\n6 0 0 0\n7 0 0 0\n8 0 0 0\n", tab);
  EXPECT_EQ(r.status, TableStatus::kTooManyRows);
  EXPECT_FALSE(tab.loaded());
}

TEST(ControlTrajectory, TablePlayedWithApproach) {
  TableTrajectory<double, 64> tab;
  tab.begin();
  for (int k = 0; k <= 40; ++k) tab.push(0.1 * k, V(0.2 + 0.1 * std::sin(0.1 * k), 0, 0));
  ASSERT_EQ(tab.finish().status, TableStatus::kOk);
  TrajectoryPlayer<double, 64> p;
  Sample home;
  MotionLimits<double> lim{1.0, 4.0, 0.2};
  ASSERT_EQ(p.plan_table(home, tab, lim, 0.0), PlanStatus::kOk);
  const Steps st = scan(p, p.total_duration() + 0.2);
  EXPECT_LE(st.q, 1e-3 * 1.0001);
  EXPECT_LT(st.qd, 5e-3);
  EXPECT_LT(st.qdd, 0.1);
}

TEST(ControlTrajectory, JogRampsAndStopsWithoutKeepalive) {
  JogGenerator<double> jog;
  Sample start;
  jog.start(start, JogFrame::kPlatform);
  JogLimits<double> lim{1.0, 2.0, 0.2};
  const bool none[3] = {false, false, false};
  const model::Mat3<double> j = model::Mat3<double>::Identity();
  const double dt = 1e-3;
  // Ramp up: after 0.25 s at 2 rad/s^2 the rate is 0.5 rad/s (setpoint 0.8).
  for (int k = 0; k < 250; ++k) jog.step(V(0.8, 0, -5.0), true, none, j, lim, dt);
  EXPECT_NEAR(jog.state().qdot[0], 0.5, 1e-9);
  EXPECT_NEAR(jog.state().qdot[2], -0.5, 1e-9);
  for (int k = 0; k < 1000; ++k) jog.step(V(0.8, 0, -5.0), true, none, j, lim, dt);
  EXPECT_NEAR(jog.state().qdot[0], 0.8, 1e-9);
  EXPECT_NEAR(jog.state().qdot[2], -1.0, 1e-9);  // clamped to max_rate
  // Keepalive gone: ramps down at the same acceleration, never a step, and stays stopped.
  double max_dv = 0;
  V prev = jog.state().qdot;
  for (int k = 0; k < 600; ++k) {
    jog.step(V(0.8, 0, -5.0), false, none, j, lim, dt);
    max_dv = std::max(max_dv, (jog.state().qdot - prev).cwiseAbs().maxCoeff());
    prev = jog.state().qdot;
  }
  EXPECT_LE(max_dv, 2.0 * dt + 1e-12);
  EXPECT_EQ(jog.state().qdot.norm(), 0.0);
  EXPECT_TRUE(jog.at_rest());
  const V q_stop = jog.state().q;
  for (int k = 0; k < 100; ++k) jog.step(V(0.8, 0, -5.0), false, none, j, lim, dt);
  EXPECT_EQ((jog.state().q - q_stop).norm(), 0.0);
}

TEST(ControlTrajectory, JogMotorFrameUsesJacobianAndStopAxis) {
  JogGenerator<double> jog;
  Sample start;
  jog.start(start, JogFrame::kMotor);
  JogLimits<double> lim{1.0, 1000.0, 0.2};
  model::Mat3<double> j;
  j << 1, 0, 0, 0, 0, 2, 0, -1, 0;
  const bool none[3] = {false, false, false};
  jog.step(V(0.1, 0.2, 0.3), true, none, j, lim, 1e-3);
  EXPECT_LT((jog.state().qdot - j * V(0.1, 0.2, 0.3)).norm(), 1e-12);
  const bool stop_first[3] = {true, false, false};
  for (int k = 0; k < 10; ++k) jog.step(V(0.1, 0.2, 0.3), true, stop_first, j, lim, 1e-3);
  EXPECT_EQ(jog.commanded_rate()[0], 0.0);
  EXPECT_NEAR(jog.commanded_rate()[1], 0.2, 1e-12);
}

}  // namespace
}  // namespace hip::control
