// tests/app/test_event_traffic.cpp: EventTrafficForecast (firmware/app/event_traffic.hpp), the
// forecast the host frame steps aside by: configured intervals (heartbeats, event timers), learned
// ones, cyclic identifiers ignored, and the extra slack after an arrival off its forecast.
#include <gtest/gtest.h>

#include "firmware/app/event_traffic.hpp"

namespace hip::app {
namespace {

constexpr hal::Nanos kMs = 1'000'000;
constexpr hal::Nanos kUs = 1'000;

hal::CanFrame frame(std::uint32_t id) {
  hal::CanFrame f;
  f.id = id;
  f.len = 1;
  return f;
}

bool busy_period(const EventTrafficForecast& f, int k) { return f.busy(k * kMs, (k + 1) * kMs); }

TEST(AppEventTraffic, ConfiguredHeartbeatIsExpectedOneIntervalLater) {
  EventTrafficForecast f(kMs);
  ASSERT_TRUE(f.expect(0x701, 10 * kMs));
  EXPECT_FALSE(busy_period(f, 0)) << "nothing forecast before the first heartbeat";
  f.observe(frame(0x701), 925 * kUs);
  EXPECT_TRUE(busy_period(f, 0)) << "seen in period 0";
  for (int k = 1; k < 20; ++k) EXPECT_EQ(busy_period(f, k), k == 10) << k;
}

TEST(AppEventTraffic, LearnsTheIntervalOfAnUnconfiguredSourceAndIgnoresCyclicOnes) {
  EventTrafficForecast f(kMs);
  f.observe(frame(0x281), 3 * kMs + 400 * kUs);
  for (int k = 0; k < 300; ++k)
    f.observe(frame(0x181), k * kMs + 200 * kUs);  // every period: cyclic
  f.observe(frame(0x281), 103 * kMs + 400 * kUs);
  for (int k = 104; k < 250; ++k) EXPECT_EQ(busy_period(f, k), k == 203) << k;
}

TEST(AppEventTraffic, AnArrivalOffItsForecastWidensTheNextWindow) {
  EventTrafficForecast f(kMs);
  ASSERT_TRUE(f.expect(0x77F, 10 * kMs));
  f.observe(frame(0x77F), 100 * kUs);
  f.observe(frame(0x77F), 10 * kMs + 100 * kUs);  // on time: the next window is period 20 alone
  for (int k = 15; k < 25; ++k) EXPECT_EQ(busy_period(f, k), k == 20) << k;
  f.observe(frame(0x77F), 20 * kMs + 950 * kUs);  // 0.85 ms late (queued behind other frames)
  EXPECT_TRUE(busy_period(f, 30));
  EXPECT_TRUE(busy_period(f, 31)) << "0.85 ms either side of 30.95 ms";
  EXPECT_FALSE(busy_period(f, 29));
  EXPECT_FALSE(busy_period(f, 32));
}

TEST(AppEventTraffic, TheTableKeepsConfiguredSourcesWhenFull) {
  EventTrafficForecast f(kMs);
  ASSERT_TRUE(f.expect(0x702, 10 * kMs));
  for (std::uint32_t id = 0x580; id < 0x580 + 2 * kEventSources; ++id)
    f.observe(frame(id), 5 * kMs);
  f.observe(frame(0x702), 40 * kMs + 500 * kUs);
  EXPECT_TRUE(busy_period(f, 50));
}

}  // namespace
}  // namespace hip::app
