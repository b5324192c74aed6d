// sim/epos/homing_mode.cpp: the homing methods' phases (homing_mode.hpp).
#include "sim/epos/homing_mode.hpp"

#include <cmath>
#include <cstdlib>

#include "firmware/canopen/cia402.hpp"

namespace hip::sim::epos {

namespace sw = canopen::cia402::sw;

void HomingMode::hold(std::int64_t position) noexcept {
  demand_ = HomingDemand{false, 0.0, position};
}

void HomingMode::start(const HomingSettings& s, const HomingSensors& now) noexcept {
  s_ = s;
  pulses_at_search_ = now.index_pulses;
  index_search_start_ = now.position;
  switch (s.method) {
    case -1:
    case -3:
      direction_ = 1;
      phase_ = Phase::kSearchStop;
      demand_ = HomingDemand{true, s.switch_speed, now.position};
      break;
    case -2:
    case -4:
      direction_ = -1;
      phase_ = Phase::kSearchStop;
      demand_ = HomingDemand{true, -s.switch_speed, now.position};
      break;
    case 33:
    case 34:
      direction_ = s.method == 34 ? 1 : -1;
      phase_ = Phase::kSearchIndex;
      demand_ = HomingDemand{true, direction_ * s.zero_speed, now.position};
      break;
    case 37:
      take_reference(now.position);
      break;
    default:
      phase_ = Phase::kError;
      hold(now.position);
      break;
  }
}

void HomingMode::interrupt(std::int64_t position) noexcept {
  if (!running()) return;
  phase_ = Phase::kIdle;
  hold(position);
}

void HomingMode::take_reference(std::int64_t reference) noexcept {
  reference_ = reference;
  phase_ = Phase::kMoveOffset;
  demand_ = HomingDemand{false, 0.0, reference + s_.home_offset};
}

std::optional<std::int64_t> HomingMode::update(const HomingSensors& now,
                                               bool profile_at_rest) noexcept {
  switch (phase_) {
    case Phase::kSearchStop: {
      // The current in the search direction: the velocity loop pushes against the stop.
      if (direction_ * now.current_A >= s_.current_threshold_A) {
        if (s_.method == -1 || s_.method == -2) {
          direction_ = -direction_;
          phase_ = Phase::kSearchIndex;
          pulses_at_search_ = now.index_pulses;
          index_search_start_ = now.position;
          demand_ = HomingDemand{true, direction_ * s_.zero_speed, now.position};
        } else {
          take_reference(now.position);
        }
      }
      return std::nullopt;
    }
    case Phase::kSearchIndex:
      if (now.index_pulses != pulses_at_search_) {
        take_reference(now.index_position);
      } else if (s_.counts_per_turn > 0 &&
                 std::llabs(now.position - index_search_start_) > s_.counts_per_turn) {
        phase_ = Phase::kError;  // a full turn without an index: the encoder has none
        hold(now.position);
      }
      return std::nullopt;
    case Phase::kMoveOffset:
      if (profile_at_rest) {
        phase_ = Phase::kAttained;
        const std::int64_t shift = s_.home_position - (reference_ + s_.home_offset);
        // The shaft keeps resting where the move ended, now in the shifted counter.
        demand_.target += shift;
        return shift;
      }
      return std::nullopt;
    default:
      return std::nullopt;
  }
}

std::uint16_t HomingMode::homing_bits() const noexcept {
  std::uint16_t b = 0;
  if (phase_ == Phase::kAttained) b |= sw::kHomingAttained | sw::kTargetReached;
  if (phase_ == Phase::kError) b |= sw::kHomingError | sw::kTargetReached;
  if (phase_ == Phase::kIdle) b |= sw::kTargetReached;  // not started, or interrupted
  return b;
}

}  // namespace hip::sim::epos
