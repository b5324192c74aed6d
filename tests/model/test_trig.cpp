// tests/model/test_trig.cpp: firmware/model/trig.hpp's sin_cos and atan2_fast against <cmath>, in
// double and float, over the range the model uses and beyond (several turns, all quadrants of
// atan2, points next to multiples of pi/2), and the <cmath> fallbacks (0/0, infinities, NaN,
// arguments past the reduction's limit).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "firmware/model/trig.hpp"

namespace hip::model {
namespace {

template <typename S>
S ulp_error(S got, S want) {
  // Error in units of the last place of max(|want|, 2^-10): absolute near zero crossings.
  const S scale = std::max(std::abs(want), S(1) / S(1024));
  return std::abs(got - want) / (scale * std::numeric_limits<S>::epsilon());
}

TEST(Trig, SinCosDoubleWithinTwoUlpsOfCmath) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-20.0, 20.0);
  double worst = 0.0;
  for (int k = 0; k < 200000; ++k) {
    const double x = k < 100 ? (k - 50) * std::numbers::pi / 4 + 1e-9 * (k % 7) : u(rng);
    const SinCos<double> sc = sin_cos(x);
    worst = std::max({worst, ulp_error(sc.s, std::sin(x)), ulp_error(sc.c, std::cos(x))});
  }
  EXPECT_LE(worst, 2.0);
  RecordProperty("worst_ulp", std::to_string(worst));
}

TEST(Trig, SinCosFloatWithinTwoUlpsOfCmath) {
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<float> u(-20.0f, 20.0f);
  float worst = 0.0f;
  for (int k = 0; k < 200000; ++k) {
    const float x = u(rng);
    const SinCos<float> sc = sin_cos(x);
    // The reference in double, rounded: the error of the float routine alone.
    worst = std::max({worst, ulp_error(sc.s, static_cast<float>(std::sin(double(x)))),
                      ulp_error(sc.c, static_cast<float>(std::cos(double(x))))});
  }
  EXPECT_LE(worst, 2.0f);
}

TEST(Trig, Atan2DoubleWithinTwoUlpsOfCmathInEveryQuadrant) {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  std::uniform_real_distribution<double> e(-30.0, 30.0);
  double worst = 0.0;
  for (int k = 0; k < 200000; ++k) {
    const double y = k % 2 ? u(rng) : u(rng) * std::exp2(e(rng)), x = u(rng);
    worst = std::max(worst, ulp_error(atan2_fast(y, x), std::atan2(y, x)));
  }
  EXPECT_LE(worst, 2.0);
  RecordProperty("worst_ulp", std::to_string(worst));
}

TEST(Trig, Atan2FloatWithinTwoUlpsOfCmath) {
  std::mt19937_64 rng(14);
  std::uniform_real_distribution<float> u(-3.0f, 3.0f);
  float worst = 0.0f;
  for (int k = 0; k < 200000; ++k) {
    const float y = u(rng), x = u(rng);
    worst = std::max(
        worst, ulp_error(atan2_fast(y, x), static_cast<float>(std::atan2(double(y), double(x)))));
  }
  EXPECT_LE(worst, 2.0f);
}

TEST(Trig, SpecialArgumentsFollowCmath) {
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(atan2_fast(0.0, 0.0), std::atan2(0.0, 0.0));
  EXPECT_EQ(atan2_fast(0.0, -1.0), std::numbers::pi);
  EXPECT_EQ(atan2_fast(-0.0, -1.0), -std::numbers::pi);
  EXPECT_TRUE(std::signbit(atan2_fast(-0.0, 2.0)));
  EXPECT_EQ(atan2_fast(1.0, 0.0), std::atan2(1.0, 0.0));
  EXPECT_EQ(atan2_fast(inf, 1.0), std::atan2(inf, 1.0));
  EXPECT_EQ(atan2_fast(1.0, -inf), std::atan2(1.0, -inf));
  EXPECT_NEAR(atan2_fast(1e300, 1e-300), std::numbers::pi / 2, 1e-16);
  EXPECT_TRUE(std::isnan(atan2_fast(nan, 1.0)));
  EXPECT_TRUE(std::isnan(sin_cos(nan).s));
  EXPECT_TRUE(std::isnan(sin_cos(inf).c));
  EXPECT_EQ(sin_cos(0.0).s, 0.0);
  EXPECT_EQ(sin_cos(0.0).c, 1.0);
  EXPECT_EQ(sin_cos(1e6).s, std::sin(1e6));  // past the reduction's limit: <cmath> itself
  EXPECT_EQ(sin_cos(-3e4f).c, std::cos(-3e4f));
}

}  // namespace
}  // namespace hip::model
