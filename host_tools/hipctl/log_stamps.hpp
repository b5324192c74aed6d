// host_tools/hipctl/log_stamps.hpp: the wall-clock stamps of the candump logs hipctl writes
// (record, dump, can dump). One time source: the frame's receive stamp (the kernel's, which the
// bus converts to CLOCK_MONOTONIC; CLOCK_MONOTONIC at reception when the bus gives none) plus ONE
// realtime offset taken when the log starts, so a stamp converted back to wall time is the
// kernel's own. Frames can still reach the socket a few microseconds out of stamp order (the
// kernel stamps a datagram before it queues it, and two senders on two CPUs race); such a stamp
// is clamped to the previous one, so the log never runs backwards, and counted (clamped()).
#pragma once

#include <cstdint>

#include "hal/can.hpp"
#include "hal/linux/monotonic_clock.hpp"

namespace hip::tools {

class LogStamps {
 public:
  LogStamps() : offset_(hal::realtime_offset()) {}
  explicit LogStamps(hal::Nanos realtime_offset) : offset_(realtime_offset) {}

  // The frame's stamp as wall time in ns (candump's seconds since the Unix epoch); `now` is the
  // monotonic time at reception, for a frame without a receive stamp. Never below the previous.
  hal::Nanos wall(const hal::CanFrame& f, hal::Nanos now) noexcept {
    hal::Nanos t = (f.timestamp != 0 ? f.timestamp : now) + offset_;
    if (have_last_ && t < last_) {
      if (last_ - t > max_clamp_) max_clamp_ = last_ - t;
      t = last_;
      ++clamped_;
    }
    have_last_ = true;
    last_ = t;
    return t;
  }

  // Monotonic time of the last stamp (wall minus the offset), for intervals between frames.
  hal::Nanos last_monotonic() const noexcept { return last_ - offset_; }
  std::uint64_t clamped() const noexcept { return clamped_; }
  hal::Nanos max_clamp() const noexcept { return max_clamp_; }  // the largest step back clamped

 private:
  hal::Nanos offset_;
  hal::Nanos last_ = 0;
  bool have_last_ = false;
  std::uint64_t clamped_ = 0;
  hal::Nanos max_clamp_ = 0;
};

}  // namespace hip::tools
