// tests/control/test_cached_exp.cpp: the filters' remembered pole (cached_exp.hpp) is exactly
// std::exp of the argument it is asked for, whether the argument repeats or changes, and the
// 32-bit path of the timing histogram's bin and its running p99 (timing_stats.hpp) give what the
// 64-bit quotient and the scan give.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

#include "firmware/control/cached_exp.hpp"
#include "firmware/control/timing_stats.hpp"

namespace hip::control {
namespace {

template <typename S>
void expect_exact() {
  CachedExp<S> e;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-3.0, 0.0);
  S x = S(-0.1);
  for (int k = 0; k < 10000; ++k) {
    if (k % 7 == 0) x = static_cast<S>(u(rng));  // mostly repeats, as the period does
    EXPECT_EQ(e(x), std::exp(x)) << x;
  }
  EXPECT_TRUE(std::isnan(e(std::numeric_limits<S>::quiet_NaN())));
  EXPECT_EQ(e(S(0)), S(1));
}

TEST(ControlCachedExp, ExactlyStdExpFloat) { expect_exact<float>(); }
TEST(ControlCachedExp, ExactlyStdExpDouble) { expect_exact<double>(); }

TEST(ControlTiming, ThirtyTwoBitBinPathMatchesSixtyFourBit) {
  // Values on both sides of 2^32 ns land in the bins the 64-bit quotient names.
  for (std::int64_t v :
       {std::int64_t{0}, std::int64_t{4'999}, std::int64_t{5'000}, std::int64_t{314'999},
        std::int64_t{0xFFFF'FFFF}, std::int64_t{0x1'0000'0000}, std::int64_t{-12'345}}) {
    DurationStats<64> s(5'000);
    s.add(v);
    const std::int64_t a = v < 0 ? -v : v;
    const std::int64_t bin = a / 5'000 < 64 ? a / 5'000 : 63;
    EXPECT_EQ(s.histogram()[static_cast<std::size_t>(bin)], 1u) << v;
  }
}

// The p99 that add() keeps against the scan over the histogram, sample by sample, for spreads
// that move it up and down and past the open-ended last bin.
TEST(ControlTiming, IncrementalP99IsThePercentileScan) {
  std::mt19937_64 rng(6);
  for (int run = 0; run < 20; ++run) {
    DurationStats<64> s(1'000);
    std::uniform_int_distribution<std::int64_t> small(0, 5'000), wide(-90'000, 90'000);
    for (int k = 0; k < 3000; ++k) {
      const bool burst = (k / 300 + run) % 3 == 0;
      s.add(burst ? wide(rng) : small(rng));
      ASSERT_EQ(s.p99(), s.percentile(99, 100)) << run << " " << k;
    }
  }
}

}  // namespace
}  // namespace hip::control
