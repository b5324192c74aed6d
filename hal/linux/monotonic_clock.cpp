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
  // Bracket the realtime read between two monotonic reads to halve the sampling error.
  const Nanos m0 = read(CLOCK_MONOTONIC);
  const Nanos r = read(CLOCK_REALTIME);
  const Nanos m1 = read(CLOCK_MONOTONIC);
  return r - (m0 + (m1 - m0) / 2);
}

void sleep_until(Nanos deadline) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(deadline % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

PeriodicTicker::PeriodicTicker(Nanos period) noexcept : PeriodicTicker(period, monotonic_clock().now()) {}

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
