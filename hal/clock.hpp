// hal/clock.hpp: time as an injected input. The firmware takes `now` from a Clock and waits on a
// Ticker; it never calls the OS clock itself. That lets one control core run in real time on
// Linux (CLOCK_MONOTONIC + clock_nanosleep), from a timer interrupt on the MCU, and in lockstep
// with the simulator under virtual time (the PX4 SITL lockstep idea).
#pragma once

#include <cstdint>

#include "hal/can.hpp"

namespace hip::hal {

class Clock {
 public:
  virtual ~Clock() = default;
  virtual Nanos now() const noexcept = 0;  // monotonic nanoseconds
};

// One wake-up of a periodic ticker.
struct Tick {
  std::uint64_t index = 0;   // k: the tick's number since start (missed ticks are skipped)
  Nanos scheduled = 0;       // the absolute deadline it was due at: start + k * period
  Nanos woke = 0;            // when the waiter actually ran
  Nanos late = 0;            // woke - scheduled (>= 0)
  std::uint32_t missed = 0;  // whole periods skipped because the previous cycle overran
};

// Waits for absolute deadlines start + k * period; never accumulates drift.
class Ticker {
 public:
  virtual ~Ticker() = default;
  virtual Tick wait_next() noexcept = 0;
  virtual Nanos period() const noexcept = 0;
};

// A clock whose time is set by its owner: the lockstep runner and deterministic tests.
class ManualClock final : public Clock {
 public:
  explicit ManualClock(Nanos start = 0) noexcept : now_(start) {}
  Nanos now() const noexcept override { return now_; }
  void set(Nanos t) noexcept { now_ = t; }
  void advance(Nanos dt) noexcept { now_ += dt; }

 private:
  Nanos now_;
};

}  // namespace hip::hal
