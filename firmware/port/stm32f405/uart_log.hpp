// firmware/port/stm32f405/uart_log.hpp: the start-up and fault log on USART1 (PA9 TX, AF7,
// 115200 8N1, polled). USART1 is the port QEMU's netduinoplus2 connects to its first -serial
// device, and a free header on ODrive-class boards. Never called from the control cycle: the
// cycle hands records to a ring that the main loop prints (docs/DESIGN.md section 4).
// Numbers are printed by hand (no printf: newlib's would bring its heap-using stdio).
#pragma once

#include <cstdint>

#include "firmware/port/stm32f405/clock_plan.hpp"

namespace hip::port::log {

inline constexpr std::uint32_t kBaud = 115'200;

void init(const ClockRates& rates) noexcept;
void put(const char* text) noexcept;
void put(char c) noexcept;
void put_u32(std::uint32_t value) noexcept;
void put_i32(std::int32_t value) noexcept;
void put_hex(std::uint32_t value) noexcept;  // 0x%08x
// The exact bits of a float, as 0x%08x, so a reader on the host can recover the value exactly.
void put_float_bits(float value) noexcept;
// A decimal rendering with `decimals` digits (for people; the bits are the record).
void put_fixed(float value, unsigned decimals) noexcept;
void line(const char* text) noexcept;  // text + "\n"

}  // namespace hip::port::log
