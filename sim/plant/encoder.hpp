// sim/plant/encoder.hpp: the incremental quadrature encoder on a motor shaft (maxon MR type L,
// 1024 CPT = 4096 quadrature counts per turn by default, configurable).
//
// counts = floor(angle * counts_per_turn / 2 pi) + index_offset (floor with 1e-9 count of slack),
// as a free-running 32-bit counter that wraps modulo 2^32 like the drive's
// (MotorFeedback::encoder_counts). The index offset is the count the drive happens to hold at
// power-up (an incremental encoder knows no absolute zero): set it to test the controller's
// homing/zero handling. latch() samples the counter the way the drive does at SYNC; latched()
// returns that sample until the next latch. set_lost(true) models a cut cable or a dead channel:
// the counter freezes and ok() reports the fault. The index channel (sim/epos/encoder_index.hpp)
// pulses at motor angle index_angle + k 2 pi and latches the count of that angle, for the drives'
// index homing methods.
#pragma once

#include <cstdint>

#include "sim/epos/encoder_index.hpp"

namespace hip::sim {

struct EncoderConfig {
  int counts_per_turn = 4096;
  std::int32_t index_offset = 0;  // counts at angle 0 (power-up offset)
  double index_angle = 0.0;       // rad, motor side: where the index pulse is
};

class QuadratureEncoder {
 public:
  explicit QuadratureEncoder(const EncoderConfig& config);

  // Follows the shaft to `angle` (rad, motor side, continuous, not wrapped).
  void update(double angle);
  std::int32_t counts() const { return counts_; }
  void latch() { latched_ = counts_; }
  std::int32_t latched() const { return latched_; }
  // The index channel: pulses passed and the count latched at the last (encoder_index.hpp).
  std::uint32_t index_pulses() const { return index_.pulses(); }
  std::int32_t index_counts() const { return index_.latched(); }
  // Starts the index channel at `angle` without a pulse (a reset of the plant's pose).
  void reset_index(double angle) { index_.reset(angle); }
  bool ok() const { return ok_; }
  void set_lost(bool lost) { ok_ = !lost; }
  const EncoderConfig& config() const { return config_; }

  // The count for an angle, without wrapping problems for any finite angle within +-2^52 counts.
  static std::int32_t counts_for(const EncoderConfig& config, double angle);

 private:
  EncoderConfig config_;
  std::int32_t counts_ = 0;
  std::int32_t latched_ = 0;
  bool ok_ = true;
  EncoderIndex index_;
};

}  // namespace hip::sim
