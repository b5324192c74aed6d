// hal/can_bit_time.hpp: how many bits a classical CAN frame occupies on the wire, and for how
// long at a given bitrate. Used by the virtual bus's bit-time model and by bus-load analysis.
// Worst case (with bit stuffing) per Davis, Burns, Bril, Lukkien, "Controller Area Network (CAN)
// schedulability analysis", Real-Time Systems 35(3), 2007, eq. (1):
//   C = g + 8n + 13 + floor((g + 8n - 1) / 4)   bits, g = 34 (11-bit id) or 54 (29-bit id),
// which includes the 3-bit interframe space and gives 55 + 10n for standard ids. The nominal
// (unstuffed) length is g + 8n + 13. A remote frame carries no data field, so n = 0 for it.
#pragma once

#include <cstdint>

#include "hal/can.hpp"

namespace hip::hal {

enum class StuffingModel : std::uint8_t { kWorstCase, kNominal };

constexpr std::uint32_t can_frame_bits(bool extended, std::uint32_t data_bytes,
                                       StuffingModel model = StuffingModel::kWorstCase) noexcept {
  const std::uint32_t g = extended ? 54u : 34u;  // bits exposed to stuffing besides the data
  const std::uint32_t body = g + 8u * data_bytes;
  const std::uint32_t stuff = model == StuffingModel::kWorstCase ? (body - 1u) / 4u : 0u;
  return body + 13u + stuff;
}

constexpr std::uint32_t can_frame_bits(const CanFrame& f,
                                       StuffingModel model = StuffingModel::kWorstCase) noexcept {
  return can_frame_bits(f.extended, f.rtr ? 0u : f.len, model);
}

// Duration of `bits` at `bitrate` bit/s in nanoseconds, rounded up (a frame is never early).
constexpr Nanos can_bits_duration(std::uint32_t bits, std::uint32_t bitrate) noexcept {
  if (bitrate == 0) return 0;
  const auto num = static_cast<std::int64_t>(bits) * 1'000'000'000;
  return (num + bitrate - 1) / bitrate;
}

}  // namespace hip::hal
