// firmware/port/stm32f405/watchdog_budget.hpp: the IWDG timeout against what the main loop does
// between two feeds (main_loop.hpp), as numbers the compiler checks and the QEMU run measures
// (tests/mcu/run_qemu_firmware.py: feed_gap_max against kFeedGapBudgetUs).
// The IWDG counts the LSI, 17..47 kHz over voltage and temperature (STM32F405 datasheet DS8626
// table 36); its setting assumes 32 kHz (watchdog.hpp), so the real timeout is as short as
// 32/47 of the nominal one. Between two feeds the main loop
//   - sleeps until the next tick and runs one cycle: a cycle that ends within its period (what the
//     supervisor's overrun check enforces) puts the next feed at most two periods after the last;
//   - formats at most kMaxLinesPerPass log lines of at most log::kLineBytes characters into the
//     ring, at most kFormatCyclesPerChar core cycles each, and never waits for the UART
//     (uart_log.hpp);
// and nothing else. Start-up's bounded waits (clock tree, CAN init) come before the watchdog
// starts.
#pragma once

#include <cstdint>

#include "firmware/port/stm32f405/uart_log.hpp"
#include "firmware/port/stm32f405/watchdog.hpp"

namespace hip::port {

inline constexpr std::uint32_t kWatchdogTimeoutMs = 20;
inline constexpr std::uint32_t kLsiNominalHz = 32'000;
inline constexpr std::uint32_t kLsiMaxHz = 47'000;
inline constexpr std::uint32_t kShortestWatchdogUs = static_cast<std::uint32_t>(
    std::uint64_t{kWatchdogTimeoutMs} * 1000u * kLsiNominalHz / kLsiMaxHz);

inline constexpr std::uint32_t kCyclePeriodUs = 1000;
inline constexpr std::uint32_t kMaxLinesPerPass = 3;  // a mode change, a fault, the alive line
// An upper bound on the core cycles to format one character, put_u32's divisions included; the
// QEMU run measures the logging after each feed against kLogBudgetUs.
inline constexpr std::uint32_t kFormatCyclesPerChar = 128;
inline constexpr std::uint32_t kCoreMhz = 168;
inline constexpr std::uint32_t kLogBudgetUs =
    kMaxLinesPerPass * log::kLineBytes * kFormatCyclesPerChar / kCoreMhz + 1;
inline constexpr std::uint32_t kFeedGapBudgetUs = 2 * kCyclePeriodUs + kLogBudgetUs;

// At least a factor 4 between the longest gap and the shortest timeout: room for a clock that
// fell back to the 16 MHz HSI (clock_tree.hpp), where everything but the period takes ~10x longer.
static_assert(4 * kFeedGapBudgetUs < kShortestWatchdogUs,
              "the IWDG timeout is too short for the main loop");
static_assert(watchdog_setting(kWatchdogTimeoutMs).rlr == kWatchdogTimeoutMs * 4,
              "IWDG reload out of range");

}  // namespace hip::port
