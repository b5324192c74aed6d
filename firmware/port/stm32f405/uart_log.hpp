// firmware/port/stm32f405/uart_log.hpp: the console log (the board's console UART, 115200 8N1, TX
// only) that never makes its caller wait. put() and friends append to the line being built; '\n'
// commits the line to a ring of kRingBytes characters, or drops it whole (and counts it) when the
// ring has no room for it. The UART's TX interrupt drains the ring (RM0090 section 30.3.2: write
// DR when TXE is set): at most two characters per interrupt on a board (data register and shift
// register), one interrupt per character time after that (87 us at 115200 baud), so a 300-character
// line costs the main loop only its formatting, never its 26 ms of transmission. Nothing in the
// cycle path polls a UART flag (tests/mcu/mcu_cycle_waits_test.cpp checks it).
// The exception: a fault handler, where no interrupt of lower urgency runs any more, and the
// self-test's exit empty the ring with flush_polled(), which polls TXE (bounded): no cycle runs
// after either.
// Numbers are printed by hand (no printf: newlib's would bring its heap-using stdio).
#pragma once

#include <cstdint>
#include <string_view>

#include "firmware/port/stm32f405/board.hpp"
#include "firmware/port/stm32f405/clock_plan.hpp"

namespace hip::port::log {

inline constexpr std::uint32_t kBaud = 115'200;
inline constexpr std::uint32_t kRingBytes = 4096;  // a power of two (SpscRing)
inline constexpr std::uint32_t kLineBytes = 512;   // longest line; longer ones are cut
// Characters written per TX interrupt at most: on a board TXE clears after two; under QEMU, whose
// UART is instantaneous and TXE never clears, the interrupt re-pends itself after this many.
inline constexpr std::uint32_t kCharsPerInterrupt = 32;
// The log's interrupt is the least urgent of the port's: the tick and CAN preempt it.
inline constexpr unsigned kIrqPriority = 12;

struct Counters {
  std::uint32_t lines_queued = 0;
  std::uint32_t lines_dropped = 0;  // the ring had no room for the whole line
  std::uint32_t lines_cut = 0;      // longer than kLineBytes: the rest was left out
  std::uint32_t chars_sent = 0;     // written to the data register by the interrupt
  std::uint32_t interrupts = 0;
  // SysTick counts spent in the TX interrupt (core clock cycles on a board; under QEMU's icount
  // each count is 1e9 / 168e6 instructions): the log's share of the CPU.
  std::uint32_t interrupt_counts = 0;
};

void init(const ClockRates& rates, const ConsoleUart& uart) noexcept;
void put(const char* text) noexcept;
void put(std::string_view text) noexcept;
void put(char c) noexcept;
void put_u32(std::uint32_t value) noexcept;
void put_i32(std::int32_t value) noexcept;
void put_hex(std::uint32_t value) noexcept;  // 0x%08x
// The exact bits of a float, as 0x%08x, so a reader on the host can recover the value exactly.
void put_float_bits(float value) noexcept;
// A decimal rendering with `decimals` digits (for people; the bits are the record).
void put_fixed(float value, unsigned decimals) noexcept;
void line(const char* text) noexcept;  // text + "\n"

const Counters& counters() noexcept;
std::uint32_t queued_bytes() noexcept;  // in the ring, not yet sent

// The TX interrupt's body (the console's vector calls it).
void on_tx_interrupt() noexcept;
// Fault handlers and the self-test's exit only: commits the partial line and sends the whole ring
// by polling TXE.
void flush_polled() noexcept;

}  // namespace hip::port::log
