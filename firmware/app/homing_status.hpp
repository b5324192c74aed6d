// firmware/app/homing_status.hpp: the homing's outcome as the host sees it: the StatusHoming frame
// (host_protocol.hpp), one axis per frame in turn, in the status rotation's spare slot
// (host_server.hpp) once the home command ran since start-up. A node that never homes (a
// calibrated machine) never sends it, so its status traffic is what it was without homing.
//
// zero_offset is the drive's position counter at theta = 0 (the master's UnitConverter offset,
// canopen/units.hpp), written as the raw int32 so that no count is lost in the node's float on the
// MCU; time is the sequence's duration in 10 ms steps, integer arithmetic as well. No heap.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>

#include "firmware/app/homing_sequence.hpp"
#include "firmware/app/host_protocol.hpp"
#include "hal/can.hpp"

namespace hip::app {

enum class HomingState : std::uint8_t { kNotRun = 0, kRunning = 1, kDone = 2, kFailed = 3 };

struct HomingStatus {
  HomingState state = HomingState::kNotRun;
  std::array<std::int32_t, 3> zero_offset{};
  hal::Nanos duration = 0;
};

inline HomingStatus homing_status(const HomingSequence& h, hal::Nanos now) noexcept {
  HomingStatus s;
  using P = HomingSequence::Phase;
  switch (h.phase()) {
    case P::kIdle:
      return s;
    case P::kDone:
      s.state = HomingState::kDone;
      break;
    case P::kRestore:
    case P::kFailed:
      s.state = HomingState::kFailed;
      break;
    default:
      s.state = HomingState::kRunning;
      break;
  }
  s.zero_offset = h.zero_offsets();
  s.duration = (s.state == HomingState::kRunning ? now : h.finished()) - h.started();
  return s;
}

inline hal::CanFrame homing_status_frame(const HomingStatus& s, std::uint8_t axis) noexcept {
  using namespace host;
  hal::CanFrame f = make_frame(*find_message(id::kStatusHoming));
  write_raw(f, signal(id::kStatusHoming, "axis"), axis);
  write_raw(f, signal(id::kStatusHoming, "state"), static_cast<std::uint32_t>(s.state));
  const std::int32_t offset = s.state == HomingState::kDone ? s.zero_offset[axis] : 0;
  write_raw(f, signal(id::kStatusHoming, "zero_offset"), static_cast<std::uint32_t>(offset));
  const hal::Nanos steps = std::clamp<hal::Nanos>(s.duration / 10'000'000, 0, 65535);
  write_raw(f, signal(id::kStatusHoming, "time"), static_cast<std::uint32_t>(steps));
  return f;
}

}  // namespace hip::app
