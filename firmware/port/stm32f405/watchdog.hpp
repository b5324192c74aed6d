// firmware/port/stm32f405/watchdog.hpp: the independent watchdog (IWDG, RM0090 chapter 21), fed
// by the control cycle: if the cycle stops running for longer than the timeout the chip resets
// and the drives see their heartbeat stop. Clocked by the ~32 kHz LSI (17..47 kHz over
// temperature, datasheet table 30), so the timeout is only accurate to about a factor 2. Once
// started it cannot be stopped. QEMU does not model it; there the writes go nowhere.
#pragma once

#include <cstdint>

namespace hip::port {

// IWDG prescaler and reload for a nominal timeout at 32 kHz: prescaler /8 (4 kHz, PR = 1), reload
// 4 counts per ms, at most 4095 (1.02 s).
struct WatchdogSetting {
  std::uint32_t pr = 1;
  std::uint32_t rlr = 0;
};

constexpr WatchdogSetting watchdog_setting(std::uint32_t timeout_ms) {
  const std::uint32_t counts = timeout_ms * 4;
  return {1, counts == 0 ? 1 : (counts > 4095 ? 4095 : counts)};
}

// Returns false if the prescaler/reload update flags never cleared (register writes not taken).
bool start_watchdog(std::uint32_t timeout_ms) noexcept;
void feed_watchdog() noexcept;

}  // namespace hip::port
