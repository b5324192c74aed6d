// tests/hal/test_clock.cpp: the Linux monotonic clock and the absolute-deadline ticker (index,
// scheduled times without drift, lateness, missed periods after an overrun), and the lockstep
// ManualTicker. Timing assertions are one-sided and loose: they check the mechanism, not speed.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

#include "hal/linux/monotonic_clock.hpp"
#include "hal/manual_ticker.hpp"

namespace hip::hal {
namespace {

TEST(HalClock, MonotonicClockAdvancesAndSleepsToAbsoluteDeadlines) {
  const MonotonicClock& c = monotonic_clock();
  const Nanos t0 = c.now();
  EXPECT_GT(t0, 0);
  sleep_until(t0 + 2'000'000);
  EXPECT_GE(c.now(), t0 + 2'000'000);
  sleep_until(t0);  // a past deadline returns at once
  const Nanos off = realtime_offset();
  EXPECT_GT(off + c.now(), Nanos{1'600'000'000} * 1'000'000'000);  // wall clock after 2020
}

// Kernel receive stamps are converted with realtime_offset() per frame and back for the logs, so
// its samples must agree even when the reading thread is preempted between its clock reads: here
// for 0.3 s of back-to-back samples with two threads spinning beside it on the machine's cores
// (a single bracketed read was off by up to milliseconds under that load). The clocks are
// not adjusted in that time beyond NTP's slew (at most 0.5 ms/s, in practice microseconds).
TEST(HalClock, RealtimeOffsetSamplesAgreeUnderLoad) {
  std::atomic<bool> stop{false};
  std::vector<std::thread> hogs;
  for (int i = 0; i < 2; ++i)
    hogs.emplace_back([&] {
      while (!stop.load(std::memory_order_relaxed)) {
      }
    });
  const Nanos t_end = monotonic_clock().now() + 300'000'000;
  Nanos lo = realtime_offset(), hi = lo;
  long samples = 0;
  while (monotonic_clock().now() < t_end) {
    const Nanos off = realtime_offset();
    lo = std::min(lo, off);
    hi = std::max(hi, off);
    ++samples;
  }
  stop = true;
  for (auto& h : hogs) h.join();
  EXPECT_GT(samples, 1000);
  EXPECT_LT(hi - lo, 20'000) << samples << " samples";
}

// On a loaded machine any wake-up may be late by whole periods, so the checks are the
// ticker's invariants, which hold whatever the scheduler does.
TEST(HalClock, TickerKeepsAbsoluteScheduleAndReportsLateness) {
  const Nanos period = 2'000'000;
  const Nanos start = monotonic_clock().now();
  PeriodicTicker t(period, start);
  std::uint64_t prev = 0;
  std::uint64_t missed = 0;
  Nanos max_late = 0;
  for (int i = 0; i < 5; ++i) {
    const Tick tick = t.wait_next();
    EXPECT_EQ(tick.index, prev + 1 + tick.missed);
    EXPECT_EQ(tick.scheduled, start + static_cast<Nanos>(tick.index) * period);  // no drift
    EXPECT_GE(tick.woke, tick.scheduled);                                        // never early
    EXPECT_EQ(tick.late, tick.woke - tick.scheduled);
    EXPECT_LT(tick.late, period);  // measured against the latest deadline passed
    prev = tick.index;
    missed += tick.missed;
    max_late = std::max(max_late, tick.late);
  }
  EXPECT_EQ(t.stats().ticks, 5u);
  EXPECT_EQ(t.stats().missed, missed);
  EXPECT_EQ(t.stats().max_late, max_late);
}

TEST(HalClock, TickerSkipsPeriodsAfterAnOverrun) {
  const Nanos period = 1'000'000;
  PeriodicTicker t(period);
  const Tick first = t.wait_next();
  sleep_until(first.woke + 5 * period + period / 2);  // the "cycle" overran by 5.5 periods
  const Tick tick = t.wait_next();
  EXPECT_GE(tick.missed, 4u);
  EXPECT_EQ(tick.index, first.index + 1 + tick.missed);
  EXPECT_LT(tick.late, period);
  const Tick next = t.wait_next();
  EXPECT_EQ(next.index, tick.index + 1 + next.missed);
  EXPECT_EQ(t.stats().missed, first.missed + tick.missed + next.missed);
}

TEST(HalClock, ManualTickerMovesVirtualTime) {
  ManualClock clock(100);
  ManualTicker t(clock, 1'000);
  Tick a = t.wait_next();
  EXPECT_EQ(a.index, 1u);
  EXPECT_EQ(clock.now(), 1'100);
  EXPECT_EQ(a.late, 0);
  clock.advance(2'500);  // the step took 2.5 periods
  Tick b = t.wait_next();
  // now 3'600: the deadline at 2'100 was skipped, the one at 3'100 is served 500 late
  EXPECT_EQ(b.missed, 1u);
  EXPECT_EQ(b.index, 3u);
  EXPECT_EQ(b.scheduled, 3'100);
  EXPECT_EQ(b.late, 500);
  EXPECT_EQ(clock.now(), 3'600);
  Tick c = t.wait_next();
  EXPECT_EQ(c.index, 4u);
  EXPECT_EQ(clock.now(), 4'100);
}

}  // namespace
}  // namespace hip::hal
