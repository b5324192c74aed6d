// firmware/control/seconds.hpp: a time difference in nanoseconds (hal::Nanos, int64) as seconds
// in the scalar S, the conversion the controller and the node make several times a cycle.
// On the Cortex-M4F an int64 to float conversion is a library call (__aeabi_l2f) and its FPU
// converts only 32-bit integers; so the value goes through int32 when it fits (under 2.1 s:
// exactly the same value, both round the same integer) and, in float only, as two 32-bit halves
// beyond that (a motion's time since its start), which is at least as accurate as the one
// rounding of the int64 (the result differs from it in the last bit at most). Double converts
// as it always did: the host's results keep their bits.
#pragma once

#include <cstdint>
#include <limits>
#include <type_traits>

namespace hip::control {

template <typename S>
constexpr S seconds(std::int64_t ns) noexcept {
  if (ns >= std::numeric_limits<std::int32_t>::min() &&
      ns <= std::numeric_limits<std::int32_t>::max())
    return S(static_cast<std::int32_t>(ns)) * S(1e-9);
  if constexpr (std::is_same_v<S, float>) {
    const auto hi = static_cast<std::int32_t>(ns >> 20);      // units of 2^20 ns (floor)
    const auto lo = static_cast<std::int32_t>(ns & 0xFFFFF);  // the rest, 0 .. 2^20 - 1 ns
    return S(hi) * S(1048576e-9) + S(lo) * S(1e-9);
  } else {
    return S(ns) * S(1e-9);
  }
}

}  // namespace hip::control
