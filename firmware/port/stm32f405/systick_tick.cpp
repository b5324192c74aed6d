// firmware/port/stm32f405/systick_tick.cpp: SysTick reload = HCLK / rate - 1 (24 bits, so rates
// down to 10 Hz at 168 MHz), core clock source, interrupt enabled.
#include "firmware/port/stm32f405/systick_tick.hpp"

#include "firmware/port/stm32f405/registers.hpp"

namespace hip::port {
namespace {

volatile TickHandler g_handler = nullptr;

// ns per SysTick count in Q24 fixed point, worked out once in start_tick: now() then scales the
// counts within the period with one 32x32->64 multiply (UMULL) and a shift instead of a 64-bit
// division (__aeabi_uldivmod, some hundred instructions) in every call. Fits 32 bits for any
// HCLK above 3.9 MHz (at 168 MHz: 99,864,381, i.e. 5.952 ns rounded to 3e-8 ns per count, under
// 0.01 ns over a whole 1 ms period).
constexpr std::uint32_t q24_per_count(std::uint32_t hclk_hz) noexcept {
  return static_cast<std::uint32_t>(((1'000'000'000ull << 24) + hclk_hz / 2) / hclk_hz);
}

// Everything now() reads, in one object: one address to load, the rest are offsets from it (the
// node and the CAN drivers call now() several dozen times a cycle).
struct TickState {
  volatile std::uint32_t ticks_lo = 0;  // split so each half is a single-copy-atomic word
  volatile std::uint32_t ticks_hi = 0;
  // ticks * period_ns, kept by the tick (an addition a tick instead of a multiply in now()),
  // split likewise; the low word changes on every tick, which now()'s re-read relies on.
  volatile std::uint32_t base_ns_lo = 0;
  volatile std::uint32_t base_ns_hi = 0;
  std::uint32_t period_ns = 1'000'000;
  std::uint32_t ns_per_count_q24 = q24_per_count(16'000'000);  // HSI until start_tick
  std::uint32_t reload = 0;  // SysTick's reload as start_tick wrote it (0, its reset value, before)
};
TickState g_tick;

}  // namespace

void start_tick(std::uint32_t hclk_hz, std::uint32_t rate_hz, TickHandler handler) noexcept {
  g_tick.ns_per_count_q24 = q24_per_count(hclk_hz);
  g_tick.period_ns = 1'000'000'000u / rate_hz;
  g_handler = handler;
  reg(core::kSysTickCsr) = 0;
  g_tick.reload = (hclk_hz / rate_hz - 1) & 0x00FFFFFFu;
  reg(core::kSysTickRvr) = g_tick.reload;
  reg(core::kSysTickCvr) = 0;
  // SHPR3[31:24] is SysTick's priority.
  reg(core::kScbShpr3) = (reg(core::kScbShpr3) & 0x00FFFFFFu) | ((kTickPriority << 4) << 24);
  reg(core::kSysTickCsr) = core::kSysTickEnable | core::kSysTickTickint | core::kSysTickClkCpu;
}

void stop_tick() noexcept { reg(core::kSysTickCsr) = 0; }

std::uint32_t tick_counter() noexcept { return reg(core::kSysTickCvr); }
std::uint32_t tick_reload() noexcept { return reg(core::kSysTickRvr); }

std::uint64_t tick_count() noexcept {
  std::uint32_t hi, lo;
  do {
    hi = g_tick.ticks_hi;
    lo = g_tick.ticks_lo;
  } while (hi != g_tick.ticks_hi);
  return (std::uint64_t{hi} << 32) | lo;
}

hal::Nanos SysTickClock::now() const noexcept {
  // Re-read when a tick interrupt lands between the reads (it changes the low word; it writes the
  // high word first, and the high word is read after the low one). A wrap that has not been
  // counted yet (SysTick pending: now() called with the tick masked, e.g. from inside the tick's
  // own handler) shows as PENDSTSET, and then the counter already belongs to the next period.
  // Six loads and one multiply: the node and the CAN drivers call this several dozen times a
  // cycle.
  std::uint32_t lo, hi, icsr, counter;
  do {
    lo = g_tick.base_ns_lo;
    hi = g_tick.base_ns_hi;
    icsr = reg(core::kScbIcsr);
    counter = tick_counter();
  } while (lo != g_tick.base_ns_lo || ((icsr ^ reg(core::kScbIcsr)) & core::kIcsrPendstset) != 0);
  std::uint64_t base = (std::uint64_t{hi} << 32) | lo;
  if ((icsr & core::kIcsrPendstset) != 0) base += g_tick.period_ns;
  const std::uint32_t elapsed = g_tick.reload - counter;
  return static_cast<hal::Nanos>(base + ((std::uint64_t{elapsed} * g_tick.ns_per_count_q24) >> 24));
}

}  // namespace hip::port

extern "C" void SysTick_Handler() {
  using namespace hip::port;
  const std::uint32_t lo = g_tick.ticks_lo + 1;
  if (lo == 0) g_tick.ticks_hi = g_tick.ticks_hi + 1;
  g_tick.ticks_lo = lo;
  const std::uint64_t base =
      ((std::uint64_t{g_tick.base_ns_hi} << 32) | g_tick.base_ns_lo) + g_tick.period_ns;
  g_tick.base_ns_hi = static_cast<std::uint32_t>(base >> 32);
  g_tick.base_ns_lo = static_cast<std::uint32_t>(base);
  if (TickHandler h = g_handler) h();
}
