// tests/epos/test_trapezoidal_profile.cpp: the PP/PV trajectory generator on its own, cycle by
// cycle at the 2.5 kHz loop rate: a long move cruises at the profile velocity, changes speed by
// at most a dt speeding up and d dt slowing down, lands exactly on the target at rest in the time
// the trapezoid takes; a short move peaks below the velocity; a target behind a moving demand is
// reached by braking and coming back; a velocity ramp holds its target.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "sim/epos/trapezoidal_profile.hpp"

namespace hip::sim::epos {
namespace {

constexpr double kCycle = 400e-6;

struct Trace {
  double peak_velocity = 0.0;
  double max_speed_up = 0.0;   // largest |v| increase in one cycle
  double max_slow_down = 0.0;  // largest |v| decrease in one cycle
  double max_position = -1e300;
  int cycles = 0;
};

Trace run_to(TrapezoidalProfile& p, double target, const TrapezoidalProfile::Limits& l,
             int limit = 100000) {
  Trace t;
  while (!p.at_rest_on(target) && t.cycles < limit) {
    const double v0 = p.velocity();
    p.step_to_position(target, l, kCycle);
    const double dv = std::abs(p.velocity()) - std::abs(v0);
    t.max_speed_up = std::max(t.max_speed_up, dv);
    t.max_slow_down = std::max(t.max_slow_down, -dv);
    t.peak_velocity = std::max(t.peak_velocity, std::abs(p.velocity()));
    t.max_position = std::max(t.max_position, p.position());
    ++t.cycles;
  }
  return t;
}

TEST(TrapezoidalProfile, LongMoveCruisesAndLandsInTheTrapezoidsTime) {
  const TrapezoidalProfile::Limits l{50000.0, 166666.7, 100000.0};  // counts/s, counts/s^2
  TrapezoidalProfile p;
  p.reset(0.0, 0.0);
  const Trace t = run_to(p, 30000.0, l);
  EXPECT_TRUE(p.at_rest_on(30000.0));
  EXPECT_DOUBLE_EQ(t.peak_velocity, l.velocity);
  EXPECT_LE(t.max_speed_up, l.acceleration * kCycle * (1 + 1e-12));
  EXPECT_LE(t.max_slow_down, l.deceleration * kCycle * (1 + 1e-12));
  EXPECT_LE(t.max_position, 30000.0 + 1e-9) << t.max_position - 30000.0;  // never beyond it
  // Ramps cover 7500 + 12500 counts, 10000 at cruise: 0.3 + 0.2 + 0.5 = 1.0 s; the discrete
  // braking bound costs a cycle or two.
  EXPECT_NEAR(t.cycles * kCycle, 1.0, 2 * kCycle);
}

TEST(TrapezoidalProfile, ShortMovePeaksBelowTheProfileVelocity) {
  const TrapezoidalProfile::Limits l{50000.0, 100000.0, 100000.0};
  TrapezoidalProfile p;
  p.reset(100.0, 0.0);
  const Trace t =
      run_to(p, -900.0, l);  // 1000 counts back: a triangle peaking at sqrt(a s) = 10000/s
  EXPECT_TRUE(p.at_rest_on(-900.0));
  EXPECT_NEAR(t.peak_velocity, 10000.0, 100.0);
  EXPECT_NEAR(t.cycles * kCycle, 0.2, 2 * kCycle);
}

TEST(TrapezoidalProfile, TargetBehindAMovingDemandBrakesAndComesBack) {
  const TrapezoidalProfile::Limits l{50000.0, 100000.0, 100000.0};
  TrapezoidalProfile p;
  p.reset(0.0, 50000.0);  // moving forward at full speed; the target is where it is now
  const Trace t = run_to(p, 0.0, l);
  EXPECT_TRUE(p.at_rest_on(0.0));
  EXPECT_LE(t.max_slow_down, l.deceleration * kCycle * (1 + 1e-12));
  EXPECT_LE(t.max_speed_up, l.acceleration * kCycle * (1 + 1e-12));
  EXPECT_NEAR(t.max_position, 50000.0 * 50000.0 / (2 * 100000.0), 25.0);  // braking distance v^2/2d
}

TEST(TrapezoidalProfile, VelocityRampReachesAndHoldsItsTarget) {
  const TrapezoidalProfile::Limits l{30000.0, 100000.0, 50000.0};
  TrapezoidalProfile p;
  p.reset(0.0, 0.0);
  int cycles = 0;
  while (p.velocity() != 20000.0 && cycles < 10000) {
    p.step_to_velocity(20000.0, l, kCycle);
    ++cycles;
  }
  EXPECT_NEAR(cycles * kCycle, 0.2, kCycle);  // 20000 / 100000
  p.step_to_velocity(90000.0, l, 1.0);        // clamped to the profile's velocity
  EXPECT_DOUBLE_EQ(p.velocity(), 30000.0);
  cycles = 0;
  while (p.velocity() != -10000.0 && cycles < 10000) {
    p.step_to_velocity(-10000.0, l, kCycle);
    ++cycles;
  }
  // 30000 -> 0 at d, then 0 -> -10000 at a: 0.6 + 0.1 s.
  EXPECT_NEAR(cycles * kCycle, 0.7, 2 * kCycle);
}

}  // namespace
}  // namespace hip::sim::epos
