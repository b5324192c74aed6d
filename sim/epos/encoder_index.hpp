// sim/epos/encoder_index.hpp: the index channel of an incremental encoder (the MR encoder's
// third channel, once per encoder turn) as the drive's encoder interface sees it: a count of the
// pulses passed and the counter latched at the last one (MotorFeedback::index_pulses /
// index_counts). The pulse sits at shaft angle index_angle + k 2 pi; every crossing, in either
// direction, is one pulse, latched at the count of the crossing angle itself, so the latched value
// does not depend on how coarsely the shaft is sampled (a real interface latches on the edge).
// Shared by the bare motor of epos-sim (simple_motor.hpp) and the plant's encoder.
#pragma once

#include <cmath>
#include <cstdint>

namespace hip::sim {

class EncoderIndex {
 public:
  explicit EncoderIndex(double index_angle = 0.0) : index_angle_(index_angle) {}

  // Starts at `angle` without a pulse.
  void reset(double angle) noexcept {
    turn_ = turn_of(angle);
    started_ = true;
  }
  // Follows the shaft to `angle`; counts_for maps an angle to the counter (the encoder's own
  // quantisation and offset).
  template <typename CountsFor>
  void update(double angle, CountsFor counts_for) noexcept {
    const double t = turn_of(angle);
    if (!started_) {
      turn_ = t;
      started_ = true;
      return;
    }
    while (t != turn_) {  // one pulse per index angle passed
      const double crossed = t > turn_ ? turn_ + 1.0 : turn_;
      turn_ += t > turn_ ? 1.0 : -1.0;
      ++pulses_;
      latched_ = counts_for(index_angle_ + crossed * 6.283185307179586);
    }
  }
  std::uint32_t pulses() const noexcept { return pulses_; }
  std::int32_t latched() const noexcept { return latched_; }
  double index_angle() const noexcept { return index_angle_; }

 private:
  double turn_of(double angle) const noexcept {
    return std::floor((angle - index_angle_) / 6.283185307179586);
  }

  double index_angle_;
  double turn_ = 0.0;
  bool started_ = false;
  std::uint32_t pulses_ = 0;
  std::int32_t latched_ = 0;
};

}  // namespace hip::sim
