// tests/canopen/test_units.cpp: drive units <-> SI at the CANopen edge, each conversion both ways:
// round trips, rounding, zero offset, gear ratio, saturation. Positions: a count reads as the
// centre of its interval (the unbiased estimate of a counter that floors, units.hpp), and an
// angle maps to the count whose interval holds it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "firmware/canopen/units.hpp"

namespace hip::canopen {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(CanopenUnits, CountsToRadDirectDrive) {
  AxisUnits<double> u{};  // 4096 counts/turn, 1:1, offset 0
  const double half = 0.5 * u.rad_per_count();
  EXPECT_DOUBLE_EQ(counts_to_rad(4096, u), 2 * kPi + half);
  EXPECT_DOUBLE_EQ(counts_to_rad(-1024, u), -kPi / 2 + half);
  EXPECT_DOUBLE_EQ(counts_to_rad(0, u), half);
  EXPECT_EQ(rad_to_counts(kPi, u), 2048);
  EXPECT_EQ(rad_to_counts(-kPi / 2, u), -1024);
}

// A counter that floors the angle (what the encoder of sim/plant and a quadrature counter do):
// reading the centre of each count leaves an error uniform in +-1/2 count with mean 0, where the
// count's lower edge would be half a count low on average.
TEST(CanopenUnits, MidCountEstimateOfAFlooringCounterIsUnbiased) {
  AxisUnits<double> u{4096, 1.0, 0, 0.181};
  const double q = u.rad_per_count();
  double sum = 0, worst = 0;
  int n = 0;
  for (double th = -0.7; th <= 0.7; th += 1.234e-5, ++n) {
    const auto c = static_cast<std::int32_t>(std::floor(th / q));
    const double err = counts_to_rad(c, u) - th;
    sum += err;
    worst = std::max(worst, std::abs(err));
  }
  EXPECT_LT(std::abs(sum / n), 0.01 * q);
  EXPECT_LE(worst, 0.5 * q + 1e-15);
}

TEST(CanopenUnits, GearRatioAndZeroOffset) {
  AxisUnits<double> u{4096, 10.0, 500, 0.181};
  // 10 motor turns = 1 link turn; theta = 0 at the lower edge of count 500.
  const double half = 0.5 * u.rad_per_count();
  EXPECT_DOUBLE_EQ(counts_to_rad(500, u), half);
  EXPECT_NEAR(counts_to_rad(500 + 40960, u), 2 * kPi + half, 1e-12);
  EXPECT_EQ(rad_to_counts(0.0, u), 500);
  EXPECT_EQ(rad_to_counts(2 * kPi, u), 500 + 40960);
  EXPECT_EQ(rad_to_counts(-2 * kPi, u), 500 - 40960);
}

TEST(CanopenUnits, CountsRoundTripIsExact) {
  AxisUnits<double> u{4096, 3.5, -1234, 0.181};
  for (std::int32_t c = -2'000'000; c <= 2'000'000; c += 977) {
    EXPECT_EQ(rad_to_counts(counts_to_rad(c, u), u), c) << c;
  }
}

TEST(CanopenUnits, RadMapsToTheCountHoldingIt) {
  AxisUnits<double> u{};
  const double q = u.rad_per_count();
  EXPECT_EQ(rad_to_counts(0.0, u), 0);
  EXPECT_EQ(rad_to_counts(0.99 * q, u), 0);
  EXPECT_EQ(rad_to_counts(1.01 * q, u), 1);
  EXPECT_EQ(rad_to_counts(-0.01 * q, u), -1);
  EXPECT_EQ(rad_to_counts(-1.01 * q, u), -2);
  EXPECT_EQ(rad_to_counts(2.5 * q, u), 2);
  // Round trip of an angle is within half a count.
  for (double th = -3.0; th <= 3.0; th += 0.0137) {
    EXPECT_LE(std::abs(counts_to_rad(rad_to_counts(th, u), u) - th), 0.5 * q + 1e-15);
  }
}

TEST(CanopenUnits, CountsSaturateAtInt32) {
  AxisUnits<double> u{};
  EXPECT_EQ(rad_to_counts(1e12, u), std::numeric_limits<std::int32_t>::max());
  EXPECT_EQ(rad_to_counts(-1e12, u), std::numeric_limits<std::int32_t>::min());
  EXPECT_EQ(rad_to_counts(std::nan(""), u), 0);
  // Offset arithmetic does not overflow at the extremes.
  AxisUnits<double> v{4096, 1.0, -100, 0.181};
  EXPECT_GT(counts_to_rad(std::numeric_limits<std::int32_t>::max(), v), 0.0);
}

TEST(CanopenUnits, TorquePermilleBothWays) {
  AxisUnits<double> u{4096, 1.0, 0, 0.2};  // rated 0.2 N*m
  EXPECT_EQ(torque_to_permille(0.2, u), 1000);
  EXPECT_EQ(torque_to_permille(-0.05, u), -250);
  EXPECT_DOUBLE_EQ(permille_to_torque(1000, u), 0.2);
  EXPECT_DOUBLE_EQ(permille_to_torque(-250, u), -0.05);
  // The torque is the motor shaft's on both sides of the edge: a gear 5:1 changes nothing.
  AxisUnits<double> g{4096, 5.0, 0, 0.2};
  EXPECT_EQ(torque_to_permille(0.2, g), 1000);
  EXPECT_DOUBLE_EQ(permille_to_torque(1000, g), 0.2);
}

// The round trip at the edge with the leg payload's 12:1 gearhead, in both scalars: every per
// mille comes back, and the motor-shaft torque comes back within half a per mille step, the gear
// ratio nowhere in it (the core's torque goes to 6071 unscaled).
template <typename S>
void expect_motor_shaft_round_trip() {
  AxisUnits<S> u{4096, S(12), 0, S(0.151)};
  AxisUnits<S> direct{4096, S(1), 0, S(0.151)};
  for (int pm = -32768; pm <= 32767; pm += 3) {
    const auto p = static_cast<std::int16_t>(pm);
    EXPECT_EQ(torque_to_permille(permille_to_torque(p, u), u), pm);
    EXPECT_EQ(permille_to_torque(p, u), permille_to_torque(p, direct));
  }
  const S step = S(0.151) / S(1000);
  for (S tau = S(-0.45); tau <= S(0.45); tau += S(0.000731)) {
    EXPECT_EQ(torque_to_permille(tau, u), torque_to_permille(tau, direct)) << tau;
    EXPECT_LE(std::abs(permille_to_torque(torque_to_permille(tau, u), u) - tau),
              S(0.5) * step * S(1.0001))
        << tau;
  }
}

TEST(CanopenUnits, TorqueRoundTripIsMotorShaftWhateverTheGear) {
  expect_motor_shaft_round_trip<double>();
  expect_motor_shaft_round_trip<float>();
}

TEST(CanopenUnits, TorqueRoundTripAndRounding) {
  AxisUnits<double> u{4096, 1.0, 0, 0.181};
  for (int pm = -32768; pm <= 32767; pm += 7) {
    EXPECT_EQ(torque_to_permille(permille_to_torque(static_cast<std::int16_t>(pm), u), u), pm);
  }
  const double step = 0.181 / 1000;
  EXPECT_EQ(torque_to_permille(0.5 * step, u), 1);
  EXPECT_EQ(torque_to_permille(-0.5 * step, u), -1);
  EXPECT_EQ(torque_to_permille(0.4 * step, u), 0);
}

TEST(CanopenUnits, TorqueSaturatesAtInt16) {
  AxisUnits<double> u{4096, 1.0, 0, 0.181};
  EXPECT_EQ(torque_to_permille(1000.0, u), 32767);
  EXPECT_EQ(torque_to_permille(-1000.0, u), -32768);
  EXPECT_EQ(torque_to_permille(std::numeric_limits<double>::infinity(), u), 32767);
  EXPECT_EQ(torque_to_permille(std::nan(""), u), 0);
}

TEST(CanopenUnits, RpmBothWays) {
  AxisUnits<double> u{};
  EXPECT_NEAR(rpm_to_rad_s(60, u), 2 * kPi, 1e-12);
  EXPECT_EQ(rad_s_to_rpm(2 * kPi, u), 60);
  // 30 r/min link speed limit through a 10:1 gear is 300 motor rpm.
  AxisUnits<double> g{4096, 10.0, 0, 0.181};
  EXPECT_EQ(rad_s_to_rpm(30 * 2 * kPi / 60, g), 300);
  EXPECT_NEAR(rpm_to_rad_s(300, g), kPi, 1e-12);
  for (int rpm = -50000; rpm <= 50000; rpm += 313) {
    EXPECT_EQ(rad_s_to_rpm(rpm_to_rad_s(rpm, g), g), rpm);
  }
}

TEST(CanopenUnits, FloatScalarForTheMcu) {
  AxisUnits<float> u{};
  EXPECT_EQ(rad_to_counts(counts_to_rad(123456, u), u), 123456);
  EXPECT_EQ(torque_to_permille(permille_to_torque(-777, u), u), -777);
}

// The rounding without std::floor (units.hpp) against the floor-based definition, in both
// scalars: halves both ways, the int16 and int32 bounds and just inside them, NaN, infinities.
template <typename I, typename S>
I reference_round_saturate(S x) {
  if (!(x == x)) return I(0);
  const S r = x < S(0) ? -std::floor(-x + S(0.5)) : std::floor(x + S(0.5));
  if (r <= S(std::numeric_limits<I>::min())) return std::numeric_limits<I>::min();
  if (r >= S(std::numeric_limits<I>::max())) return std::numeric_limits<I>::max();
  return static_cast<I>(r);
}

template <typename S>
void expect_rounding_as_floor() {
  std::vector<S> xs = {S(0),
                       S(-0.0),
                       S(0.49999997),
                       S(0.5),
                       S(-0.5),
                       S(1.5),
                       S(-1.5),
                       S(2.5),
                       S(-2.5),
                       S(32766.5),
                       S(32767),
                       S(32767.4),
                       S(32767.5),
                       S(-32767.5),
                       S(-32768),
                       S(-32768.5),
                       S(2147483520),
                       S(-2147483520),
                       S(2147483647.0),
                       S(-2147483648.0),
                       S(4e9),
                       S(-4e9),
                       std::numeric_limits<S>::infinity(),
                       -std::numeric_limits<S>::infinity(),
                       std::numeric_limits<S>::quiet_NaN()};
  for (int k = -20000; k <= 20000; ++k) xs.push_back(S(k) * S(0.37));
  for (const S x : xs) {
    EXPECT_EQ((detail::round_saturate<std::int16_t>(x)),
              (reference_round_saturate<std::int16_t>(x)))
        << x;
    EXPECT_EQ((detail::round_saturate<std::int32_t>(x)),
              (reference_round_saturate<std::int32_t>(x)))
        << x;
  }
}

TEST(CanopenUnits, RoundSaturateMatchesFloorDefinition) {
  expect_rounding_as_floor<float>();
  expect_rounding_as_floor<double>();
}

// The master's form (rad_per_count worked out once) gives the same bits as the units' form.
TEST(CanopenUnits, CountsToRadPrecomputedIsTheSame) {
  AxisUnits<float> u{};
  u.gear_ratio = 51.0f;
  u.zero_offset = -123456;
  const float rpc = u.rad_per_count();
  for (std::int32_t c : {0, 1, -1, 4095, -4096, 1 << 20, std::numeric_limits<std::int32_t>::max(),
                         std::numeric_limits<std::int32_t>::min()}) {
    EXPECT_EQ(counts_to_rad(c, u), counts_to_rad(c, u.zero_offset, rpc)) << c;
  }
}

}  // namespace
}  // namespace hip::canopen
