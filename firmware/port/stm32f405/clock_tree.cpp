// firmware/port/stm32f405/clock_tree.cpp: RM0090 section 7.2 sequence: HSE on, voltage scale 1,
// flash wait states before the speed-up, PLL on, prescalers, switch SYSCLK, each step checked.
#include "firmware/port/stm32f405/clock_tree.hpp"

#include "firmware/port/stm32f405/registers.hpp"

namespace hip::port {
namespace {

// HSE start-up is typically 2 ms (ST's HSE_STARTUP_TIMEOUT is 100 ms); 400000 polls of a few
// cycles at 16 MHz is ~100 ms. PLL lock is ~0.1 ms; the switch takes a few cycles.
constexpr std::uint32_t kHsePolls = 400'000;
constexpr std::uint32_t kPllPolls = 100'000;
constexpr std::uint32_t kSwitchPolls = 10'000;

bool wait_bits(std::uintptr_t address, std::uint32_t mask, std::uint32_t value,
               std::uint32_t polls) {
  for (std::uint32_t i = 0; i < polls; ++i) {
    if ((reg(address) & mask) == value) return true;
  }
  return false;
}

ClockResult stay_on_hsi(ClockResult r, ClockFault why) {
  reg(rcc::kCfgr) &= ~rcc::kCfgrSwMask;  // SYSCLK = HSI, prescalers /1
  reg(rcc::kCfgr) &= ~((0x7u << rcc::kCfgrPpre1Shift) | (0x7u << rcc::kCfgrPpre2Shift));
  r.rates = ClockRates{};
  r.final_fault = why;
  if (r.first_fault == ClockFault::kNone) r.first_fault = why;
  return r;
}

}  // namespace

ClockResult configure_clock_tree(std::uint32_t hse_hz) noexcept {
  ClockResult r{};
  reg(rcc::kCr) |= rcc::kCrHsion;
  reg(rcc::kCr) |= rcc::kCrHseon;
  bool from_hse = wait_bits(rcc::kCr, rcc::kCrHserdy, rcc::kCrHserdy, kHsePolls);
  PllFactors pll = from_hse ? pll_factors(hse_hz) : pll_factors(kHsiHz);
  if (!from_hse || !pll.ok) {
    r.first_fault = ClockFault::kHseTimeout;
    reg(rcc::kCr) &= ~rcc::kCrHseon;
    from_hse = false;
    pll = pll_factors(kHsiHz);
  }

  // Voltage scale 1 allows 168 MHz (RM0090 section 5.1.4).
  reg(rcc::kApb1enr) |= rcc::kApb1Pwr;
  reg(pwr::kCr) |= pwr::kCrVos;

  const BusPlan plan =
      bus_plan(pll.sysclk_hz, from_hse ? ClockSource::kHsePll : ClockSource::kHsiPll);
  const std::uint32_t ws = flash_wait_states(plan.rates.hclk_hz);
  reg(flash::kAcr) = ws | flash::kAcrPrften | flash::kAcrIcen | flash::kAcrDcen;
  if ((reg(flash::kAcr) & flash::kAcrLatencyMask) != ws)
    return stay_on_hsi(r, ClockFault::kFlashLatency);

  reg(rcc::kCr) &= ~rcc::kCrPllon;
  reg(rcc::kPllcfgr) = pllcfgr_value(pll, from_hse);
  reg(rcc::kCr) |= rcc::kCrPllon;
  if (!wait_bits(rcc::kCr, rcc::kCrPllrdy, rcc::kCrPllrdy, kPllPolls)) {
    return stay_on_hsi(r, ClockFault::kPllTimeout);
  }

  std::uint32_t cfgr = reg(rcc::kCfgr);
  cfgr &= ~((0xFu << rcc::kCfgrHpreShift) | (0x7u << rcc::kCfgrPpre1Shift) |
            (0x7u << rcc::kCfgrPpre2Shift) | rcc::kCfgrSwMask);
  cfgr |=
      (plan.ppre1 << rcc::kCfgrPpre1Shift) | (plan.ppre2 << rcc::kCfgrPpre2Shift) | rcc::kCfgrSwPll;
  reg(rcc::kCfgr) = cfgr;
  if (!wait_bits(rcc::kCfgr, 0x3u << rcc::kCfgrSwsShift, rcc::kCfgrSwPll << rcc::kCfgrSwsShift,
                 kSwitchPolls)) {
    return stay_on_hsi(r, ClockFault::kSwitchTimeout);
  }
  r.rates = plan.rates;
  return r;
}

}  // namespace hip::port
