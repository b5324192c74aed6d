// tests/control/test_pid.cpp: the PID's anti-windup (clamping and back-calculation), the
// derivative filter on the measured rate (cutoff in Hz) and the motion observer that gives the PID
// its angle and rate (motion_observer.hpp): no lag on modelled motion, finer than one count.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "firmware/control/motion_observer.hpp"
#include "firmware/control/pid.hpp"
#include "firmware/control/rate_filter.hpp"

namespace hip::control {
namespace {

TEST(ControlPid, TermsInPhysicalUnits) {
  Pid<double> pid;
  PidGains<double> g{2.0, 0.0, 0.05, 60.0, 1.0, 0.0};
  // 0.1 rad error, 0.2 rad/s rate error: 0.2 N*m + 0.01 N*m, plus 0.03 feedforward.
  const auto t = pid.update(g, 0.1, 0.2, 0.0, 0.0, 0.03, 10.0, 1e-3);
  EXPECT_NEAR(t.p, 0.2, 1e-15);
  EXPECT_NEAR(t.d, 0.01, 1e-15);
  EXPECT_NEAR(t.output, 0.24, 1e-15);
  EXPECT_FALSE(t.saturated);
}

// A plant that cannot follow (a wall): the error stays at 1 rad for 2 s while the output is
// saturated. Without anti-windup the integral would reach ki * 2 = 20 N*m.
TEST(ControlPid, AntiWindupBoundsIntegralWhileSaturated) {
  PidGains<double> g{1.0, 10.0, 0.0, 60.0, 5.0, 0.0};  // clamping only
  Pid<double> pid;
  for (int k = 0; k < 2000; ++k) pid.update(g, 1.0, 0.0, 0.0, 0.0, 0.0, 1.5, 1e-3);
  // Clamping stops integration once the output saturates: I stops near limit - p = 0.5.
  EXPECT_LE(pid.integral(), 0.5 + 0.01 + 1e-12);
  EXPECT_GE(pid.integral(), 0.5 - 1e-12);

  g.tracking_time = 0.01;  // with back-calculation the integral settles where output = limit
  Pid<double> bc;
  for (int k = 0; k < 2000; ++k) bc.update(g, 1.0, 0.0, 0.0, 0.0, 0.0, 1.5, 1e-3);
  EXPECT_NEAR(bc.integral(), 0.5, 0.02);

  // Recovery: when the error reverses, a wound-up integrator would hold the output saturated
  // for seconds; here the output leaves the limit at once.
  const auto t = bc.update(g, -0.1, 0.0, 0.0, 0.0, 0.0, 1.5, 1e-3);
  EXPECT_FALSE(t.saturated);
  EXPECT_LT(t.output, 0.5);

  // The hard bound: integral_limit.
  PidGains<double> g2{0.0, 100.0, 0.0, 60.0, 0.3, 0.0};
  Pid<double> p2;
  for (int k = 0; k < 1000; ++k) p2.update(g2, 1.0, 0.0, 0.0, 0.0, 0.0, 100.0, 1e-3);
  EXPECT_DOUBLE_EQ(p2.integral(), 0.3);
}

TEST(ControlPid, IntegralFrozenWhenDisabled) {
  PidGains<double> g{1.0, 10.0, 0.0, 60.0, 5.0, 0.0};
  Pid<double> pid;
  for (int k = 0; k < 100; ++k) pid.update(g, 0.1, 0, 0, 0, 0, 10, 1e-3, false);
  EXPECT_EQ(pid.integral(), 0.0);
}

// The rate filter is first order with its -3 dB point at the configured cutoff.
TEST(ControlPid, DerivativeFilterCutoff) {
  const double dt = 1e-3, fc = 50.0;
  auto gain_at = [&](double f) {
    RateFilter<double> rf;
    rf.reset(0.0);
    double peak = 0;
    const double w = 2 * M_PI * f;
    for (int k = 1; k <= 4000; ++k) {
      const double r = rf.update(std::sin(w * k * dt) / w, true, dt, fc);  // true rate: cos
      if (k > 2000) peak = std::max(peak, std::abs(r));
    }
    return peak;
  };
  EXPECT_NEAR(gain_at(2.0), 1.0, 0.01);
  EXPECT_NEAR(gain_at(fc), 1.0 / std::sqrt(2.0), 0.06);  // ZOH-exact pole, small sampling warp
  EXPECT_LT(gain_at(300.0), 0.25);
  // A constant ramp is estimated exactly in steady state.
  RateFilter<double> rf;
  rf.reset(0.0);
  for (int k = 1; k <= 500; ++k) rf.update(0.7 * k * dt, true, dt, fc);
  EXPECT_NEAR(rf.rate(), 0.7, 1e-9);
}

TEST(ControlPid, RateFilterSkipsStaleSamplesWithoutSpikes) {
  RateFilter<double> rf;
  rf.reset(0.0);
  const double dt = 1e-3;
  double theta = 0;
  for (int k = 1; k <= 300; ++k) {
    theta = 0.5 * k * dt;
    const bool fresh = (k % 7) != 0;  // every 7th TPDO lost
    rf.update(theta, fresh, dt, 60.0);
    if (k > 100) {
      EXPECT_NEAR(rf.rate(), 0.5, 1e-6) << k;
    }
  }
}

TEST(ControlPid, QuantisedPositionNoiseIsAttenuated) {
  // One count at 4096 counts/turn; a slow ramp quantised to counts.
  const double count = 2 * M_PI / 4096, dt = 1e-3;
  RateFilter<double> rf;
  rf.reset(0.0);
  double worst = 0;
  for (int k = 1; k <= 3000; ++k) {
    const double theta = std::round(0.3 * k * dt / count) * count;
    rf.update(theta, true, dt, 60.0);
    if (k > 500) worst = std::max(worst, std::abs(rf.rate() - 0.3));
  }
  EXPECT_LT(worst, 0.6);  // raw differences are 0 or 1.53 rad/s
}

// The encoder as the plant has it (floor) read as the centre of its count (canopen units.hpp).
double mid_count(double theta) {
  const double count = 2 * M_PI / 4096;
  return (std::floor(theta / count) + 0.5) * count;
}

// A fast sinusoidal motion (0.4 rad at 1.5 Hz, ~3.8 rad/s peak, ~2.5 counts per period) with
// its acceleration known: the observer's angle beats the count's own resolution and its rate has
// no lag, where filtered differences at the same bandwidth lag by 1 / (2 pi fc).
TEST(ControlMotionObserver, ModelledMotionHasNoLagAndSubCountAngle) {
  const double dt = 1e-3, fo = 48.0, a = 0.4, w = 2 * M_PI * 1.5;
  const double count = 2 * M_PI / 4096;
  MotionObserver<double> ob;
  RateFilter<double> rf;
  double e2 = 0, m2 = 0, worst_rate = 0, worst_rf = 0;
  int n = 0;
  for (int k = 0; k <= 4000; ++k) {
    const double t = k * dt;
    const double u = -a * w * w * std::sin(w * (t - 0.5 * dt));  // mean over the last period
    const double th = a * std::sin(w * t), thd = a * w * std::cos(w * t);
    const double meas = mid_count(th);
    ob.update(meas, true, k == 0 ? 0.0 : u, dt, fo);
    rf.update(meas, true, dt, fo);
    if (k < 500) continue;
    ++n;
    e2 += (ob.theta() - th) * (ob.theta() - th);
    m2 += (meas - th) * (meas - th);
    worst_rate = std::max(worst_rate, std::abs(ob.rate() - thd));
    worst_rf = std::max(worst_rf, std::abs(rf.rate() - thd));
  }
  const double rms = std::sqrt(e2 / n), rms_meas = std::sqrt(m2 / n);
  EXPECT_NEAR(rms_meas, count / std::sqrt(12.0), 0.1 * count);  // the count's own error
  EXPECT_LT(rms, 0.7 * rms_meas);                               // measured 0.57 of it
  EXPECT_LT(worst_rate, 0.15);                 // rad/s, of 3.8 peak (measured 0.113)
  EXPECT_GT(worst_rf, 0.08 * a * w * w / fo);  // the filter's lag a w^2 / (2 pi fc), roughly
  EXPECT_GT(worst_rf, 3 * worst_rate);
}

// Without a model input (PID alone) it is a plain filter of the measurement: exact on a constant
// rate in steady state, and a lost sample only means one cycle of prediction (no spike).
TEST(ControlMotionObserver, ModelFreeRampAndStaleSamples) {
  const double dt = 1e-3;
  MotionObserver<double> ob;
  for (int k = 0; k <= 600; ++k) {
    const double th = 0.2 + 0.5 * k * dt;
    const bool fresh = k == 0 || (k % 7) != 0;  // every 7th TPDO lost
    ob.update(th, fresh, 0.0, dt, 48.0);
    if (k > 300) {
      EXPECT_NEAR(ob.rate(), 0.5, 1e-6) << k;
      EXPECT_NEAR(ob.theta(), th, 1e-8) << k;
    }
  }
}

// The error poles are where the bandwidth puts them: after a step of the measurement the error
// decays as (1 + c k) p^k with p = exp(-2 pi fo dt), critically damped (no ringing).
TEST(ControlMotionObserver, CriticallyDampedAtTheBandwidth) {
  const double dt = 1e-3, fo = 30.0;
  MotionObserver<double> ob;
  ob.update(0.0, true, 0.0, dt, fo);
  int sign_changes = 0;
  double last = 1.0, e40 = 0;
  for (int k = 1; k <= 200; ++k) {
    ob.update(1.0, true, 0.0, dt, fo);
    const double e = 1.0 - ob.theta();
    if ((e > 0) != (last > 0) && std::abs(e) > 1e-12) ++sign_changes;
    if (std::abs(e) > 1e-12) last = e;
    if (k == 40) e40 = std::abs(e);
  }
  EXPECT_LE(sign_changes, 1);  // one overshoot at most (the type-2 loop's zero), no ringing
  const double p = std::exp(-2 * M_PI * fo * dt);
  EXPECT_LT(e40, 40 * std::pow(p, 40.0));
  EXPECT_NEAR(ob.rate(), 0.0, 1e-6);
}

}  // namespace
}  // namespace hip::control
