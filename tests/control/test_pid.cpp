// tests/control/test_pid.cpp: the PID's anti-windup (clamping and back-calculation) and the
// derivative filter on the measured rate (cutoff in Hz).
#include <gtest/gtest.h>

#include <cmath>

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

}  // namespace
}  // namespace hip::control
