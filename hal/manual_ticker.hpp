// hal/manual_ticker.hpp: a Ticker over a ManualClock for lockstep runs: wait_next() moves the
// clock to the next deadline instead of sleeping, so the firmware's cycle loop runs unchanged
// under virtual time (the PX4 SITL lockstep idea). Overruns show up exactly as on Linux:
// if the owner has moved the clock past deadlines, those ticks are reported as missed.
#pragma once

#include "hal/clock.hpp"

namespace hip::hal {

class ManualTicker final : public Ticker {
 public:
  // First deadline at start + period.
  ManualTicker(ManualClock& clock, Nanos period, Nanos start) noexcept
      : clock_(clock), period_(period > 0 ? period : 1), start_(start) {}
  ManualTicker(ManualClock& clock, Nanos period) noexcept
      : ManualTicker(clock, period, clock.now()) {}

  Tick wait_next() noexcept override {
    Tick t;
    std::uint64_t k = next_;
    const Nanos now = clock_.now();
    Nanos due = start_ + static_cast<Nanos>(k) * period_;
    if (now > due) {  // overrun: skip to the latest deadline that has passed
      const auto latest = static_cast<std::uint64_t>((now - start_) / period_);
      t.missed = static_cast<std::uint32_t>(latest - k);
      k = latest;
      due = start_ + static_cast<Nanos>(k) * period_;
    } else {
      clock_.set(due);
    }
    t.index = k;
    t.scheduled = due;
    t.woke = clock_.now();
    t.late = t.woke - due;
    next_ = k + 1;
    return t;
  }
  Nanos period() const noexcept override { return period_; }

 private:
  ManualClock& clock_;
  Nanos period_;
  Nanos start_;
  std::uint64_t next_ = 1;
};

}  // namespace hip::hal
