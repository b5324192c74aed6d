// firmware/port/stm32f405/watchdog.cpp: RM0090 section 21.3: start (0xCCCC) first, which also
// starts the LSI, then unlock (0x5555), write PR and RLR, wait for PVU/RVU to clear (bounded).
#include "firmware/port/stm32f405/watchdog.hpp"

#include "firmware/port/stm32f405/registers.hpp"

namespace hip::port {

bool start_watchdog(std::uint32_t timeout_ms) noexcept {
  const WatchdogSetting s = watchdog_setting(timeout_ms);
  reg(iwdg::kKr) = iwdg::kKeyStart;
  reg(iwdg::kKr) = iwdg::kKeyUnlock;
  reg(iwdg::kPr) = s.pr;
  reg(iwdg::kRlr) = s.rlr;
  // The update crosses into the LSI domain: a few LSI periods (~0.2 ms); 100000 polls is plenty.
  bool taken = false;
  for (std::uint32_t i = 0; i < 100'000; ++i) {
    if ((reg(iwdg::kSr) & (iwdg::kSrPvu | iwdg::kSrRvu)) == 0) {
      taken = true;
      break;
    }
  }
  reg(iwdg::kKr) = iwdg::kKeyFeed;
  return taken;
}

void feed_watchdog() noexcept { reg(iwdg::kKr) = iwdg::kKeyFeed; }

}  // namespace hip::port
