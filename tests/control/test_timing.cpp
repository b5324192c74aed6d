// tests/control/test_timing.cpp: timing statistics (min, max, mean, histogram p99, misses) and
// the SPSC telemetry ring (order, full ring drops, two threads).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <thread>

#include "firmware/control/seconds.hpp"
#include "firmware/control/telemetry_ring.hpp"
#include "firmware/control/timing_stats.hpp"

namespace hip::control {
namespace {

TEST(ControlTiming, StatsAndPercentile) {
  DurationStats<64> s(1000);                    // 1 us bins
  for (int k = 0; k < 990; ++k) s.add(10'500);  // bin 10
  for (int k = 0; k < 10; ++k) s.add(40'200);   // bin 40: the top 1 %
  EXPECT_EQ(s.count(), 1000u);
  EXPECT_EQ(s.min(), 10'500);
  EXPECT_EQ(s.max(), 40'200);
  EXPECT_EQ(s.mean(), (990 * 10'500 + 10 * 40'200) / 1000);
  EXPECT_EQ(s.p99(), 11'000);  // upper edge of the bin holding the 99th percentile
  EXPECT_EQ(s.percentile(1, 1), 41'000);
  s.add(5'000'000);  // beyond the last bin: reported as max
  EXPECT_EQ(s.percentile(1, 1), 5'000'000);
}

TEST(ControlTiming, CycleTimingJitterAndMisses) {
  CycleTiming ct(1'000'000);
  TimingInput in;
  in.period_ns = 0;
  ct.add(in);  // no measurement yet: ignored
  EXPECT_EQ(ct.jitter().count(), 0u);
  for (int k = 0; k < 100; ++k) {
    in.period_ns = 1'000'000 + (k % 2 ? 3'000 : -3'000);
    in.stage_ns = {20'000, 8'000, 5'000, 1'000};
    in.deadline_missed = k == 50;
    ct.add(in);
  }
  EXPECT_EQ(ct.jitter().min(), -3'000);
  EXPECT_EQ(ct.jitter().max(), 3'000);
  EXPECT_EQ(ct.jitter().mean(), 0);
  EXPECT_EQ(ct.jitter().p99(), 4'000);  // |jitter| 3 us in the 2..4 us bin
  EXPECT_EQ(ct.stage(TimingStage::kControl).max(), 8'000);
  EXPECT_EQ(ct.deadline_misses(), 1u);
}

TEST(ControlTelemetryRing, OrderAndDrops) {
  TelemetryRing<int, 4> r;
  int v = 0;
  EXPECT_FALSE(r.pop(v));
  for (int k = 0; k < 4; ++k) EXPECT_TRUE(r.push(k));
  EXPECT_FALSE(r.push(99));
  EXPECT_EQ(r.dropped(), 1u);
  for (int k = 0; k < 4; ++k) {
    ASSERT_TRUE(r.pop(v));
    EXPECT_EQ(v, k);
  }
  EXPECT_TRUE(r.empty());
  for (int k = 0; k < 10; ++k) {  // indices wrap
    EXPECT_TRUE(r.push(k));
    ASSERT_TRUE(r.pop(v));
    EXPECT_EQ(v, k);
  }
}

TEST(ControlTelemetryRing, TwoThreadsSeeEveryRecordInOrder) {
  struct Rec {
    std::uint64_t seq;
    std::uint64_t check;
  };
  static TelemetryRing<Rec, 256> r;
  constexpr std::uint64_t kN = 50'000;
  std::thread producer([] {
    for (std::uint64_t k = 0; k < kN;) {
      if (r.push(Rec{k, k * 2654435761u})) {
        ++k;
      } else {
        std::this_thread::yield();
      }
    }
  });
  std::uint64_t expect = 0;
  Rec rec{};
  while (expect < kN) {
    if (r.pop(rec)) {
      ASSERT_EQ(rec.seq, expect);
      ASSERT_EQ(rec.check, expect * 2654435761u);
      ++expect;
    }
  }
  producer.join();
  EXPECT_TRUE(r.empty());
}

// Nanoseconds to seconds (seconds.hpp): double exactly as S(ns) * 1e-9; float the same bits
// below 2^31 ns, and beyond it within one rounding of the exact value (a motion's time).
TEST(ControlTiming, SecondsConversion) {
  for (std::int64_t ns :
       {std::int64_t{0}, std::int64_t{1}, std::int64_t{-1}, std::int64_t{1'500'000},
        std::int64_t{2'147'483'647}, std::int64_t{2'147'483'648}, std::int64_t{-2'147'483'649},
        std::int64_t{9'000'123'456}, std::int64_t{123'456'789'012}}) {
    EXPECT_EQ(seconds<double>(ns), static_cast<double>(ns) * 1e-9) << ns;
    const double exact = static_cast<double>(ns) * 1e-9;
    const float f = seconds<float>(ns);
    if (ns >= INT32_MIN && ns <= INT32_MAX) {
      EXPECT_EQ(f, static_cast<float>(static_cast<std::int32_t>(ns)) * 1e-9f) << ns;
    } else {
      EXPECT_NEAR(f, exact, 2.0 * std::abs(exact) * std::numeric_limits<float>::epsilon()) << ns;
    }
  }
}

}  // namespace
}  // namespace hip::control
