// sim/plant/encoder.cpp: quantisation and 32-bit wrap of the quadrature counter (encoder.hpp).
#include "sim/plant/encoder.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace hip::sim {

QuadratureEncoder::QuadratureEncoder(const EncoderConfig& config)
    : config_(config), index_(config.index_angle) {
  if (config.counts_per_turn <= 0)
    throw std::invalid_argument("encoder: counts_per_turn must be positive");
  counts_ = latched_ = config.index_offset;
}

std::int32_t QuadratureEncoder::counts_for(const EncoderConfig& config, double angle) {
  // 1e-9 count (~1.5e-12 rad) of slack below each boundary: the constraint projection leaves
  // 1e-17 rad residue at exact poses, which must not read as one count less (e.g. -1 at home).
  const double c = std::floor(angle * config.counts_per_turn / (2.0 * std::numbers::pi) + 1e-9);
  // Modulo 2^32 through unsigned arithmetic (well defined), then the two's complement view.
  const auto raw = static_cast<std::uint32_t>(static_cast<std::int64_t>(c)) +
                   static_cast<std::uint32_t>(config.index_offset);
  return static_cast<std::int32_t>(raw);
}

void QuadratureEncoder::update(double angle) {
  if (!ok_) return;
  counts_ = counts_for(config_, angle);
  index_.update(angle, [this](double a) { return counts_for(config_, a); });
}

}  // namespace hip::sim
