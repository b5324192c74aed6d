// sim/epos/homing_mode.hpp: the emulated EPOS4's homing mode (6060 = 6; CiA 402-2 section 9, the
// EPOS4 firmware specification's "Homing mode"): the search for a reference on the motor shaft and
// the re-zeroing of the position counter on it.
//
// Methods (6098):
//   -1 / -2  current threshold positive / negative with index: run at the switch search speed
//            (6099:01) towards the mechanical stop until the current reaches 30B2 in the search
//            direction, then back at the zero search speed (6099:02) to the first index pulse;
//            the reference is the count latched at that pulse.
//   -3 / -4  current threshold positive / negative: the reference is the position where the
//            current reached 30B2 (the stop itself).
//   33 / 34  index pulse, negative / positive: the first index pulse at the zero search speed.
//   37       actual position: the reference is where the shaft stands (a fixture or a pin).
// Then the shaft moves from the reference by the home offset 607C (profile at the switch search
// speed) and the counter is shifted so that the end of that move, reference + 607C, reads 30B1
// (the reference itself 30B1 - 607C), exactly: whatever the loops leave of the move's last count
// does not enter the new zero. All
// ramps use the homing acceleration 609A. Statusword (homing_bits()): bit 10 target reached
// while not started or interrupted (controlword bit 4 = 0) and once attained or failed, bit 12
// homing attained, bit 13 homing error (an index search that meets no index within one turn);
// all three clear while the homing runs.
//
// The drive runs the motion through its own profile generator (PV for the searches, PP for the
// offset move and the hold), see Epos4Drive::cascade_inputs.
#pragma once

#include <cstdint>
#include <optional>

namespace hip::sim::epos {

// The methods this emulator runs, the set 6098 accepts.
inline constexpr bool homing_method_supported(std::int64_t m) noexcept {
  return (m >= -4 && m <= -1) || m == 33 || m == 34 || m == 37;
}

struct HomingSettings {
  int method = 37;
  double switch_speed = 0.0;         // counts/s, > 0
  double zero_speed = 0.0;           // counts/s, > 0
  double current_threshold_A = 0.0;  // 30B2
  std::int64_t home_offset = 0;      // 607C, counts
  std::int64_t home_position = 0;    // 30B1, counts
  std::int64_t counts_per_turn = 0;  // for the index search's one-turn limit
};

// What the drive reads at each step, in its unwrapped counter.
struct HomingSensors {
  std::int64_t position = 0;
  double current_A = 0.0;
  std::uint32_t index_pulses = 0;   // encoder index pulses seen so far
  std::int64_t index_position = 0;  // the counter at the last of them
};

// What the profile generator is asked for.
struct HomingDemand {
  bool velocity = false;  // true: run at `speed` counts/s (PV), false: rest on `target` (PP)
  double speed = 0.0;
  std::int64_t target = 0;
};

class HomingMode {
 public:
  enum class Phase : std::uint8_t {
    kIdle,
    kSearchStop,
    kSearchIndex,
    kMoveOffset,
    kAttained,
    kError
  };

  // Not started, holding `position` (enable, mode switch).
  void reset(std::int64_t position) noexcept {
    phase_ = Phase::kIdle;
    hold(position);
  }
  // Controlword bit 4 rose: homing starts from the shaft's state.
  void start(const HomingSettings& s, const HomingSensors& now) noexcept;
  // Controlword bit 4 fell, the mode was left or the power stage went off: the homing stops where
  // it is (not attained unless it already was).
  void interrupt(std::int64_t position) noexcept;
  // One drive step. Returns the counter shift to apply (new = old + shift) at the step the
  // reference is taken as home, once.
  std::optional<std::int64_t> update(const HomingSensors& now, bool profile_at_rest) noexcept;

  HomingDemand demand() const noexcept { return demand_; }
  Phase phase() const noexcept { return phase_; }
  bool running() const noexcept {
    return phase_ == Phase::kSearchStop || phase_ == Phase::kSearchIndex ||
           phase_ == Phase::kMoveOffset;
  }
  // Statusword bits 10, 12, 13 (see the header).
  std::uint16_t homing_bits() const noexcept;
  // After a shift the hold target moves with the counter.
  void shifted(std::int64_t shift) noexcept { demand_.target += shift; }

 private:
  void take_reference(std::int64_t reference) noexcept;
  void hold(std::int64_t position) noexcept;

  HomingSettings s_{};
  Phase phase_ = Phase::kIdle;
  HomingDemand demand_{};
  int direction_ = 1;  // of the search for the stop (or the index)
  std::int64_t reference_ = 0;
  std::uint32_t pulses_at_search_ = 0;
  std::int64_t index_search_start_ = 0;
};

}  // namespace hip::sim::epos
