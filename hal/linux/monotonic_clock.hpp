// hal/linux/monotonic_clock.hpp: real time on Linux. MonotonicClock reads CLOCK_MONOTONIC (never
// steps with NTP or settimeofday); PeriodicTicker sleeps with clock_nanosleep(TIMER_ABSTIME) to
// absolute deadlines start + k * period, so wake-up jitter never accumulates into drift, and
// reports how late each wake-up was and how many periods an overrun skipped (the per-cycle
// figures ODrive-style telemetry counts as missed deadlines).
#pragma once

#include <cstdint>

#include "hal/clock.hpp"

namespace hip::hal {

class MonotonicClock final : public Clock {
 public:
  Nanos now() const noexcept override;
};

// The process-wide monotonic clock (stateless; any instance reads the same time).
const MonotonicClock& monotonic_clock() noexcept;

// CLOCK_REALTIME minus CLOCK_MONOTONIC now: add it to a monotonic time for wall-clock time
// (candump logs), subtract it from a kernel (realtime) timestamp for monotonic time. Within about a
// microsecond of the true offset even when the caller is preempted while reading the clocks (the
// narrowest of several bracketed reads), so stamps converted one way and back stay in order.
Nanos realtime_offset() noexcept;

// Sleeps until the absolute CLOCK_MONOTONIC time `deadline` (restarts after signals).
void sleep_until(Nanos deadline) noexcept;

struct TickerStats {
  std::uint64_t ticks = 0;
  std::uint64_t missed = 0;  // periods skipped in total
  Nanos max_late = 0;
  Nanos total_late = 0;
};

class PeriodicTicker final : public Ticker {
 public:
  // The first deadline is start + period; start defaults to now.
  explicit PeriodicTicker(Nanos period) noexcept;
  PeriodicTicker(Nanos period, Nanos start) noexcept;

  // Sleeps until the next deadline. When the caller is already past it (the last cycle
  // overran), it does not sleep: it reports the latest passed deadline and the skipped ones.
  Tick wait_next() noexcept override;
  Nanos period() const noexcept override { return period_; }
  const TickerStats& stats() const noexcept { return stats_; }

 private:
  Nanos period_;
  Nanos start_;
  std::uint64_t next_ = 1;
  TickerStats stats_{};
};

}  // namespace hip::hal
