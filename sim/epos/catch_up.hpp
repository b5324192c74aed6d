// sim/epos/catch_up.hpp: how epos-sim's drives and motors keep up with real time: fixed steps on
// an absolute grid (start + k * step) up to the wake-up's time, caught up step by step when the
// wake-up is late, but at most `max_run` of it per wake-up. A wake-up later than that means the
// process itself was not running (a stall of the host: a real drive never stops); running the
// whole gap would replay motion the master never commanded at that time, and one long step would
// integrate the motor that long under one current. So the drives' time jumps over the excess
// (dropped: the motors stand still over it) and each such stall is counted with its size.
//
// epos-sim's bound, kMaxCatchUp: a wake-up late by less is scheduling jitter of a loaded host and
// is caught up whole (200 steps of a few microseconds each); the master's own tolerance for
// missing feedback (10 cycles of 1 ms on the software bus, firmware/app/node_config.hpp) has
// tripped before a longer gap ends, so replaying more would only be motion nobody commanded.
#pragma once

#include <algorithm>
#include <cstdint>

#include "hal/can.hpp"

namespace hip::sim::epos {

inline constexpr hal::Nanos kMaxCatchUp = 20'000'000;

struct StallStats {
  std::uint64_t stalls = 0;  // wake-ups beyond max_run
  hal::Nanos dropped = 0;    // time not run, summed
  hal::Nanos longest = 0;    // the largest single drop
};

class CatchUp {
 public:
  CatchUp(hal::Nanos start, hal::Nanos step, hal::Nanos max_run) noexcept
      : start_(start), step_(step), max_run_(max_run), sim_now_(start) {}

  // The last grid point at or before real time `now`.
  hal::Nanos due(hal::Nanos now) const noexcept { return start_ + (now - start_) / step_ * step_; }
  // At a wake-up, before its frames are handed over (so they are stamped near their arrival):
  // jumps the drives' time to max_run before due(now) if it is further behind; returns the time
  // dropped (0: none).
  hal::Nanos drop_stall(hal::Nanos now) noexcept {
    const hal::Nanos behind = due(now) - sim_now_;
    if (behind <= max_run_) return 0;
    const hal::Nanos drop = behind - max_run_;
    sim_now_ += drop;  // stays on the grid: behind and max_run are whole steps
    ++stats_.stalls;
    stats_.dropped += drop;
    stats_.longest = std::max(stats_.longest, drop);
    return drop;
  }
  // Runs advance(t, step) for every grid step from the drives' time up to due(now).
  template <class Advance>
  void run(hal::Nanos now, Advance&& advance) {
    for (const hal::Nanos end = due(now); sim_now_ < end; sim_now_ += step_)
      advance(sim_now_, step_);
  }

  hal::Nanos sim_now() const noexcept { return sim_now_; }
  hal::Nanos max_run() const noexcept { return max_run_; }
  const StallStats& stats() const noexcept { return stats_; }

 private:
  hal::Nanos start_, step_, max_run_;
  hal::Nanos sim_now_;
  StallStats stats_;
};

}  // namespace hip::sim::epos
