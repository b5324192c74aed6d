// firmware/port/stm32f405/systick_tick.hpp: the 1 kHz control tick and the monotonic clock, both
// from SysTick on the core clock (ARMv7-M ARM section B3.3). SysTick rather than TIM2: it is
// clocked from HCLK on every STM32 and in QEMU (whose TIM2-5 model runs at a fixed 48 MHz that
// does not follow the clock tree), so the same reload gives 1 kHz on the board and in emulation.
// The tick handler calls one registered function: the control cycle.
#pragma once

#include <cstdint>

#include "hal/clock.hpp"

namespace hip::port {

using TickHandler = void (*)();

// Lowest urgency of the port's interrupts: CAN (BxCan::kIrqPriority) preempts the cycle.
inline constexpr unsigned kTickPriority = 8;

// Starts SysTick at `rate_hz` from a core clock of `hclk_hz`; `handler` runs in the interrupt.
void start_tick(std::uint32_t hclk_hz, std::uint32_t rate_hz, TickHandler handler) noexcept;
void stop_tick() noexcept;

// Raw counter for measuring spans inside one tick: SysTick counts down from reload() to 0.
std::uint32_t tick_counter() noexcept;
std::uint32_t tick_reload() noexcept;
std::uint64_t tick_count() noexcept;  // ticks since start_tick

// hal::Clock on the tick: whole ticks plus the fraction read from the counter.
class SysTickClock final : public hal::Clock {
 public:
  hal::Nanos now() const noexcept override;
};

}  // namespace hip::port
