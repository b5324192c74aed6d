// firmware/port/stm32f405/clock_tree.hpp: bring the clock tree to 168 MHz from the crystal
// (clock_plan.hpp has the numbers). Every wait on a ready bit is bounded: when the crystal, the
// PLL or the switch does not come up (a broken board, or QEMU, whose RCC is not modelled and
// reads as zero), the tree stays on the 16 MHz HSI and says so; it never hangs.
#pragma once

#include <cstdint>
#include <string_view>

#include "firmware/port/stm32f405/clock_plan.hpp"

namespace hip::port {

// What went wrong, if anything, on the way to 168 MHz; the rates say what the chip runs at.
enum class ClockFault : std::uint8_t {
  kNone,
  kHseTimeout,     // crystal did not start: PLL fed from HSI instead
  kFlashLatency,   // wait states did not read back: stayed on HSI (never overclock flash)
  kPllTimeout,     // PLL did not lock: stayed on HSI
  kSwitchTimeout,  // SYSCLK did not switch to the PLL: back on HSI
};

constexpr std::string_view clock_fault_name(ClockFault f) {
  switch (f) {
    case ClockFault::kNone:
      return "none";
    case ClockFault::kHseTimeout:
      return "hse_timeout";
    case ClockFault::kFlashLatency:
      return "flash_latency";
    case ClockFault::kPllTimeout:
      return "pll_timeout";
    case ClockFault::kSwitchTimeout:
      return "switch_timeout";
  }
  return "unknown";
}

struct ClockResult {
  ClockRates rates{};
  ClockFault first_fault = ClockFault::kNone;
  ClockFault final_fault = ClockFault::kNone;  // the one that decided where the tree ended up
};

// ODrive v3-class boards carry an 8 MHz crystal (the Netduino Plus 2 has 25 MHz; both work).
inline constexpr std::uint32_t kBoardHseHz = 8'000'000u;

ClockResult configure_clock_tree(std::uint32_t hse_hz = kBoardHseHz) noexcept;

}  // namespace hip::port
