// firmware/port/stm32f405/clock_plan.hpp: the clock tree as numbers, worked out at compile time:
// PLL factors M, N, P, Q for 168 MHz SYSCLK and 48 MHz USB from the crystal (HSE) or the internal
// 16 MHz oscillator (HSI), the bus prescalers (AHB 168, APB1 42, APB2 84 MHz: the maximum each
// bus allows) and the flash wait states (RM0090 section 6.3.3 and table 10, 2.7-3.6 V: one wait
// state per 30 MHz of HCLK). Pure arithmetic, unit-tested on the host; clock_tree.cpp applies it.
#pragma once

#include <cstdint>

namespace hip::port {

inline constexpr std::uint32_t kHsiHz = 16'000'000u;
inline constexpr std::uint32_t kTargetSysclkHz = 168'000'000u;
inline constexpr std::uint32_t kUsbClockHz = 48'000'000u;

struct PllFactors {
  bool ok = false;
  std::uint32_t m = 0, n = 0, p = 0, q = 0;
  std::uint32_t sysclk_hz = 0, usb_hz = 0;
};

// RM0090 section 7.3.2 limits: 2 <= M <= 63 with VCO input 1..2 MHz (2 MHz recommended for less
// jitter), 50 <= N <= 432 with VCO output 100..432 MHz, P in {2,4,6,8}, 2 <= Q <= 15. Picks the
// largest VCO input that divides the source exactly and gives SYSCLK and 48 MHz USB exactly.
constexpr PllFactors pll_factors(std::uint32_t source_hz,
                                 std::uint32_t sysclk_hz = kTargetSysclkHz) {
  for (std::uint32_t m = 2; m <= 63; ++m) {
    if (source_hz % m != 0) continue;
    const std::uint32_t vco_in = source_hz / m;
    if (vco_in < 1'000'000u || vco_in > 2'000'000u) continue;
    for (std::uint32_t p = 2; p <= 8; p += 2) {
      const std::uint64_t vco_out = std::uint64_t{sysclk_hz} * p;
      if (vco_out < 100'000'000u || vco_out > 432'000'000u || vco_out % vco_in != 0) continue;
      const auto n = static_cast<std::uint32_t>(vco_out / vco_in);
      if (n < 50 || n > 432 || vco_out % kUsbClockHz != 0) continue;
      const auto q = static_cast<std::uint32_t>(vco_out / kUsbClockHz);
      if (q < 2 || q > 15) continue;
      return {true, m, n, p, q, sysclk_hz, static_cast<std::uint32_t>(vco_out / q)};
    }
  }
  return {};
}

// RCC_PLLCFGR value (source bit 22 set for HSE).
constexpr std::uint32_t pllcfgr_value(const PllFactors& f, bool from_hse) {
  return f.m | (f.n << 6) | (((f.p / 2) - 1) << 16) | ((from_hse ? 1u : 0u) << 22) | (f.q << 24);
}

// What the tree runs at after start-up; clock_tree.cpp fills it and everything that derives a
// rate (SysTick, USART baud, CAN bit timing) reads it.
enum class ClockSource : std::uint8_t { kHsi, kHsePll, kHsiPll };

struct ClockRates {
  ClockSource source = ClockSource::kHsi;
  std::uint32_t sysclk_hz = kHsiHz;
  std::uint32_t hclk_hz = kHsiHz;
  std::uint32_t apb1_hz = kHsiHz;
  std::uint32_t apb2_hz = kHsiHz;
};

// Bus prescalers for a SYSCLK: APB1 at most 42 MHz, APB2 at most 84 MHz (RM0090 section 7.2).
// Returned as RCC_CFGR PPRE codes (0 = /1, 4 = /2, 5 = /4, 6 = /8, 7 = /16) and the rates.
struct BusPlan {
  std::uint32_t ppre1 = 0, ppre2 = 0;
  ClockRates rates{};
};

constexpr std::uint32_t ppre_code(std::uint32_t div) {
  switch (div) {
    case 1:
      return 0;
    case 2:
      return 4;
    case 4:
      return 5;
    case 8:
      return 6;
    default:
      return 7;
  }
}

constexpr BusPlan bus_plan(std::uint32_t sysclk_hz, ClockSource source) {
  std::uint32_t d1 = 1, d2 = 1;
  while (sysclk_hz / d1 > 42'000'000u && d1 < 16) d1 *= 2;
  while (sysclk_hz / d2 > 84'000'000u && d2 < 16) d2 *= 2;
  return {
      ppre_code(d1), ppre_code(d2), {source, sysclk_hz, sysclk_hz, sysclk_hz / d1, sysclk_hz / d2}};
}

// Flash wait states for HCLK at 2.7-3.6 V (RM0090 table 10): 0 up to 30 MHz, +1 per 30 MHz.
constexpr std::uint32_t flash_wait_states(std::uint32_t hclk_hz) {
  return hclk_hz == 0 ? 0 : (hclk_hz - 1) / 30'000'000u;
}

// A timer clocked from APBx runs at twice the bus rate whenever the APB prescaler is not 1.
constexpr std::uint32_t apb_timer_clock(std::uint32_t hclk_hz, std::uint32_t apb_hz) {
  return apb_hz == hclk_hz ? apb_hz : 2 * apb_hz;
}

// USART_BRR for 16x oversampling: USARTDIV = f / (16 baud) as 12.4 fixed point, rounded.
constexpr std::uint32_t usart_brr(std::uint32_t pclk_hz, std::uint32_t baud) {
  return (pclk_hz + baud / 2) / baud;
}

}  // namespace hip::port
