// hal/linux/monotonic_clock.cpp: CLOCK_MONOTONIC, clock_nanosleep(TIMER_ABSTIME) and the
// periodic ticker's lateness and missed-period accounting (see the header).
#include "hal/linux/monotonic_clock.hpp"

#include <cerrno>
#include <ctime>

namespace hip::hal {

namespace {
Nanos read(clockid_t id) noexcept {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<Nanos>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
}  // namespace

Nanos MonotonicClock::now() const noexcept { return read(CLOCK_MONOTONIC); }

const MonotonicClock& monotonic_clock() noexcept {
  static const MonotonicClock clock;
  return clock;
}

Nanos realtime_offset() noexcept {
  // The realtime read is bracketed between two monotonic reads; the offset is taken at the
  // bracket's middle, so its error is at most half the bracket. One bracket alone is not enough on
  // a loaded host: a preemption between the reads widens it to milliseconds, and kernel receive
  // stamps converted with such an offset run backwards. So the narrowest of several brackets is
  // used, stopping early once one is tight.
  constexpr int kTries = 8;
  constexpr Nanos kTight = 1'000;
  Nanos best_width = -1, best = 0;
  for (int i = 0; i < kTries; ++i) {
    const Nanos m0 = read(CLOCK_MONOTONIC);
    const Nanos r = read(CLOCK_REALTIME);
    const Nanos m1 = read(CLOCK_MONOTONIC);
    if (best_width < 0 || m1 - m0 < best_width) {
      best_width = m1 - m0;
      best = r - (m0 + (m1 - m0) / 2);
    }
    if (best_width <= kTight) break;
  }
  return best;
}

void sleep_until(Nanos deadline) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(deadline % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

PeriodicTicker::PeriodicTicker(Nanos period) noexcept
    : PeriodicTicker(period, monotonic_clock().now()) {}

PeriodicTicker::PeriodicTicker(Nanos period, Nanos start) noexcept
    : period_(period > 0 ? period : 1), start_(start) {}

Tick PeriodicTicker::wait_next() noexcept {
  Tick t;
  std::uint64_t k = next_;
  Nanos due = start_ + static_cast<Nanos>(k) * period_;
  Nanos now = monotonic_clock().now();
  if (now < due) {
    sleep_until(due);
    now = monotonic_clock().now();
  }
  if (now - due >= period_) {  // whole periods have passed since `due`: skip them
    const auto latest = static_cast<std::uint64_t>((now - start_) / period_);
    t.missed = static_cast<std::uint32_t>(latest - k);
    k = latest;
    due = start_ + static_cast<Nanos>(k) * period_;
  }
  t.index = k;
  t.scheduled = due;
  t.woke = now;
  t.late = now - due;
  next_ = k + 1;
  ++stats_.ticks;
  stats_.missed += t.missed;
  stats_.total_late += t.late;
  if (t.late > stats_.max_late) stats_.max_late = t.late;
  return t;
}

}  // namespace hip::hal
