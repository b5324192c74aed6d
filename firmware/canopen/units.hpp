// firmware/canopen/units.hpp: the one place where drive units meet SI units
// (docs/DESIGN.md section 4).
// Position actual (6064) is in quadrature counts of the motor encoder, torque (6071/6077) in per
// mille of the motor rated torque (6076), velocity (606C/60FF) in motor rpm. Inside the firmware
// everything is SI: angles and rates on the link side (theta in rad, thetadot in rad/s, the
// model's joint coordinates, paper eq. 1-8), torque at the motor shaft (tau in N*m, what the
// control core computes and what 6071 means: the gearhead's ratio and efficiency belong to the
// dynamics model, eq. 34-35, so the edge does not convert torque through the gear).
//
//   theta     = 2*pi * (counts - zero_offset + 1/2) / (counts_per_turn * gear_ratio)
//   per mille = 1000 * tau / rated_torque, rounded half away from zero, saturated to int16
//   rpm       = thetadot * gear_ratio * 60 / (2*pi)
//
// Why the half count: a quadrature counter changes its count at fixed edges of the code wheel,
// whichever way the shaft turns, so count c means the shaft is somewhere in [edge c, edge c+1):
// the counter floors the angle. The centre of that interval is the unbiased estimate (the
// estimation error is uniform in +-1/2 count, mean 0); the interval's lower edge, which the
// plain product gives, is biased by half a count (0.044 deg at 4096 counts/turn, 1:1), and a
// position loop around it holds the shaft half a count off its target on average. zero_offset
// is the count whose interval begins at theta = 0 (the home pose lies on an edge of it).
// The other way, rad_to_counts gives the count whose interval holds theta (floor), so
// rad_to_counts(counts_to_rad(c)) == c exactly.
//
// Templated on the scalar: double on the host, float on the Cortex-M4F.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

namespace hip::canopen {

template <typename S>
struct AxisUnits {
  std::int32_t counts_per_turn = 4096;  // quadrature counts per motor turn (MR 1024 CPT x 4)
  S gear_ratio = S(1);                  // motor turns per link turn (theta_motor = ratio * theta)
  std::int32_t zero_offset = 0;         // counts at theta = 0 (the home pose)
  S rated_torque = S(0.151);            // N*m at the motor shaft, 6076 (drive_config.hpp)

  static constexpr S kTwoPi = S(6.283185307179586476925286766559);

  constexpr S rad_per_count() const noexcept { return kTwoPi / (S(counts_per_turn) * gear_ratio); }
};

namespace detail {
// Rounds half away from zero and saturates into [lo, hi]; NaN maps to 0 (never UB).
// floor(|x| + 1/2) as a truncating conversion (a >= 1/2 > 0, so truncation is the floor), checked
// against the bounds first so that the conversion is always in range: the same result as with
// std::floor, without floor's library call on the MCU (the Cortex-M4F has no rounding instruction).
template <typename I, typename S>
I round_saturate(S x) noexcept {
  static_assert(sizeof(I) <= sizeof(std::int32_t), "the truncation goes through int32");
  if (!(x == x)) return I(0);
  constexpr S neg_lo = -S(std::numeric_limits<I>::min());  // an integer: 2^15 or 2^31
  constexpr S hi = S(std::numeric_limits<I>::max());       // an integer (2^31 in float)
  const bool negative = x < S(0);
  const S a = (negative ? -x : x) + S(0.5);
  if (negative) {
    if (a >= neg_lo) return std::numeric_limits<I>::min();  // floor(a) >= -lo
    return static_cast<I>(-static_cast<std::int32_t>(a));   // a < 2^31: fits
  }
  if (a >= hi) return std::numeric_limits<I>::max();  // floor(a) >= hi
  return static_cast<I>(static_cast<std::int32_t>(a));
}

// Floors and saturates into [lo, hi]; NaN maps to 0.
template <typename I, typename S>
I floor_saturate(S x) noexcept {
  if (!(x == x)) return I(0);
  constexpr S lo = S(std::numeric_limits<I>::min());
  constexpr S hi = S(std::numeric_limits<I>::max());
  const S r = std::floor(x);
  if (r <= lo) return std::numeric_limits<I>::min();
  if (r >= hi) return std::numeric_limits<I>::max();
  return static_cast<I>(r);
}
}  // namespace detail

// Counts (6064) -> link angle theta (rad): the centre of the count's interval (see the header).
template <typename S>
constexpr S counts_to_rad(std::int32_t counts, const AxisUnits<S>& u) noexcept {
  const std::int64_t rel = std::int64_t{counts} - std::int64_t{u.zero_offset};
  return (S(rel) + S(0.5)) * u.rad_per_count();
}

// The same with the units' rad_per_count() worked out once (the master's per-drive constant): the
// cycle's conversion without a division, and in 32 bits while counts - zero_offset fits them (an
// int64 to float conversion is a library call on a Cortex-M4F). The result is the same bits.
template <typename S>
constexpr S counts_to_rad(std::int32_t counts, std::int32_t zero_offset, S rad_per_count) noexcept {
  const std::int64_t rel = std::int64_t{counts} - std::int64_t{zero_offset};
  const bool narrow = rel >= std::numeric_limits<std::int32_t>::min() &&
                      rel <= std::numeric_limits<std::int32_t>::max();
  const S r = narrow ? S(static_cast<std::int32_t>(rel)) : S(rel);
  return (r + S(0.5)) * rad_per_count;
}

// Link angle theta (rad) -> counts (607A): the count whose interval holds theta (the count the
// encoder shows at theta), saturated to int32.
template <typename S>
std::int32_t rad_to_counts(S theta, const AxisUnits<S>& u) noexcept {
  const S rel = theta / u.rad_per_count();
  return detail::floor_saturate<std::int32_t>(rel + S(u.zero_offset));
}

// Motor-shaft torque tau (N*m) -> per mille of rated motor torque (6071), saturated to int16.
template <typename S>
std::int16_t torque_to_permille(S tau, const AxisUnits<S>& u) noexcept {
  return detail::round_saturate<std::int16_t>(S(1000) * tau / u.rated_torque);
}

// Per mille of rated motor torque (6077 / 6071) -> motor-shaft torque tau (N*m).
template <typename S>
constexpr S permille_to_torque(std::int16_t permille, const AxisUnits<S>& u) noexcept {
  return S(permille) * u.rated_torque / S(1000);
}

// Motor rpm (606C) -> link rate thetadot (rad/s).
template <typename S>
constexpr S rpm_to_rad_s(std::int32_t rpm, const AxisUnits<S>& u) noexcept {
  return S(rpm) * AxisUnits<S>::kTwoPi / (S(60) * u.gear_ratio);
}

// Link rate thetadot (rad/s) -> motor rpm (60FF), rounded, saturated to int32.
template <typename S>
std::int32_t rad_s_to_rpm(S thetadot, const AxisUnits<S>& u) noexcept {
  return detail::round_saturate<std::int32_t>(thetadot * u.gear_ratio * S(60) /
                                              AxisUnits<S>::kTwoPi);
}

}  // namespace hip::canopen
