// tests/mcu/mcu_cycle_waits_test.cpp: the production image's main loop (main_loop.hpp: the node's
// cycle, the watchdog feed, the e-stop input, the LED and the log) and the console log, compiled
// for the host against the simulated chip of fake_chip.hpp with every flag a driver could wait
// for held "not ready" (the UART's TXE, the CAN TX mailboxes). A pass that polls a flag reads
// that register thousands of times; a pass that only checks reads it a few times. Also: the log
// drops whole lines (and counts them) when its ring is full, and drains in order once TXE sets.
#include <gtest/gtest.h>

#include <string>

#include "firmware/app/controller_node.hpp"
#include "firmware/app/node_config.hpp"
#include "firmware/model/default_parameters.hpp"
#include "firmware/port/stm32f405/boards/all.hpp"
#include "firmware/port/stm32f405/bxcan.hpp"
#include "firmware/port/stm32f405/gpio.hpp"
#include "firmware/port/stm32f405/main_loop.hpp"
#include "firmware/port/stm32f405/registers.hpp"
#include "firmware/port/stm32f405/systick_tick.hpp"
#include "firmware/port/stm32f405/uart_log.hpp"
#include "firmware/port/stm32f405/watchdog_budget.hpp"
#include "tests/mcu/fake_chip.hpp"

namespace hip::port {
namespace {

using test::chip;

// Register accesses of one address in one pass above which the pass waits on it. The clock
// (SysTick) is read a few times per timing stage; a polled wait reads its flag until a bound of
// 100,000 polls.
constexpr std::uint32_t kMaxAccessesPerPass = 64;

ClockRates rates_168mhz() {
  ClockRates r;
  r.sysclk_hz = r.hclk_hz = 168'000'000;
  r.apb1_hz = 42'000'000;
  r.apb2_hz = 84'000'000;
  return r;
}

struct Image {
  SysTickClock clock;
  BxCan can{clock};
  app::ControllerNode node{can, clock, app::make_node_config(model::default_parameters<double>())};
  MainLoop loop{node, clock, boards::odrive_v3};
};

TEST(McuCycleWaits, NoPassOfTheMainLoopPollsAPeripheralFlag) {
  test::reset_chip();
  const Board& b = boards::odrive_v3;
  gpio::apply_board(b);
  log::init(rates_168mhz(), b.console);
  static Image img;  // the node is large: static, as in the image
  ASSERT_EQ(img.can.init(rates_168mhz(), b.can), CanInitStatus::kOk);
  start_tick(168'000'000, 1000, MainLoop::on_tick);
  img.loop.start();
  chip().txe = false;                 // the UART never takes a character
  chip().can_mailboxes_free = false;  // no frame ever leaves
  std::uint32_t worst = 0;
  std::uintptr_t worst_at = 0;
  const std::uint32_t passes = MainLoop::kAliveEvery + 10;  // includes an alive line
  for (std::uint32_t i = 0; i < passes; ++i) {
    // Half way, the e-stop loop opens (GPIO4 = PA3 reads high): its frames go out in the passes.
    if (i == passes / 2) chip().regs[gpio_base(GpioPort::kA) + gpio::kIdr] = 1u << 3;
    wait_for_interrupt();  // the tick this pass waits for
    chip().clear_counts();
    img.loop.run_once();
    const auto [addr, n] = chip().hottest();
    if (n > worst) {
      worst = n;
      worst_at = addr;
    }
  }
  EXPECT_LE(worst, kMaxAccessesPerPass)
      << "register 0x" << std::hex << worst_at << " accessed " << std::dec << worst
      << " times in one pass: a polled wait in the cycle path";
  EXPECT_EQ(img.loop.stats().passes, passes);
  // The log lines were queued, never sent, never waited for; once TXE sets they all come out.
  EXPECT_EQ(log::counters().chars_sent, 0u);
  EXPECT_EQ(log::counters().lines_dropped, 0u);
  chip().txe = true;
  for (int i = 0; i < 1000 && log::queued_bytes() > 0; ++i) wait_for_interrupt();
  const std::string out = chip().output();
  std::printf("%s", out.c_str());
  EXPECT_NE(out.find("firmware: mode configuring"), std::string::npos);
  EXPECT_NE(out.find("firmware: alive cycles=10000 "), std::string::npos);
  EXPECT_NE(out.find("firmware: e-stop input active"), std::string::npos);
  // One e-stop frame when the input turned active (debounced: kAssertSamples passes after it
  // opened), then one every kEstopRepeat passes.
  const std::uint32_t active_passes = passes - passes / 2 - (EstopDebounce::kAssertSamples - 1);
  EXPECT_EQ(img.loop.stats().estop_frames, (active_passes - 1) / MainLoop::kEstopRepeat + 1);
  std::printf("worst register accesses in one pass: %u (at 0x%lx)\n", worst,
              static_cast<unsigned long>(worst_at));
}

// The detector itself: the fault path's polled flush, run where a pass would run, is caught.
TEST(McuCycleWaits, APolledWaitIsSeen) {
  test::reset_chip();
  log::init(rates_168mhz(), boards::plain_f405.console);
  chip().txe = false;
  log::line("a line that can never be sent");
  chip().clear_counts();
  log::flush_polled();
  EXPECT_GT(chip().hottest().second, kMaxAccessesPerPass);
  EXPECT_EQ(chip().hottest().first, boards::plain_f405.console.base + usart::kSr);
}

TEST(McuLog, AFullRingDropsWholeLinesCountsThemAndDrainsInOrder) {
  test::reset_chip();
  log::init(rates_168mhz(), boards::plain_f405.console);
  chip().txe = false;
  const log::Counters before = log::counters();
  const std::string text(99, 'x');  // 100 bytes a line with its newline
  std::string expected;
  std::uint32_t accepted = 0, dropped = 0;
  for (int i = 0; i < 60; ++i) {
    const std::uint32_t queued = log::counters().lines_queued, lost = log::counters().lines_dropped;
    chip().clear_counts();
    log::put(static_cast<char>('A' + i % 26));
    log::line(text.c_str() + 1);
    EXPECT_LE(chip().hottest().second, 2u) << "line " << i << " waited on the UART";
    if (log::counters().lines_queued == queued + 1) {
      ++accepted;
      expected += static_cast<char>('A' + i % 26) + text.substr(1) + "\n";
    } else {
      EXPECT_EQ(log::counters().lines_dropped, lost + 1);
      ++dropped;
    }
  }
  EXPECT_EQ(accepted, log::kRingBytes / 100);  // 40 lines of 100 bytes fit in 4096
  EXPECT_EQ(dropped, 60 - accepted);
  EXPECT_EQ(log::counters().lines_dropped - before.lines_dropped, dropped);
  EXPECT_EQ(log::queued_bytes(), accepted * 100);
  // TXE sets: the interrupt drains what was accepted, in order, kCharsPerInterrupt at a time.
  chip().txe = true;
  for (int i = 0; i < 1000 && log::queued_bytes() > 0; ++i) wait_for_interrupt();
  EXPECT_EQ(log::queued_bytes(), 0u);
  EXPECT_EQ(chip().output(), expected);
}

TEST(McuLog, ALongLineIsCutNotOverrun) {
  test::reset_chip();
  log::init(rates_168mhz(), boards::plain_f405.console);
  const std::uint32_t cut = log::counters().lines_cut;
  const std::string text(log::kLineBytes * 2, 'y');
  log::line(text.c_str());
  EXPECT_EQ(log::counters().lines_cut, cut + 1);
  for (int i = 0; i < 100 && log::queued_bytes() > 0; ++i) wait_for_interrupt();
  EXPECT_EQ(chip().output(), std::string(log::kLineBytes - 1, 'y') + "\n");
}

TEST(McuWatchdog, BudgetFitsTheShortestTimeout) {
  // LSI at its fastest, 47 kHz, against the 32 kHz the reload assumes.
  EXPECT_EQ(kShortestWatchdogUs, 13'617u);
  EXPECT_EQ(kLogBudgetUs, 3u * log::kLineBytes * 128u / 168u + 1u);
  EXPECT_EQ(kFeedGapBudgetUs, 2000u + kLogBudgetUs);
  EXPECT_LT(4 * kFeedGapBudgetUs, kShortestWatchdogUs);
}

}  // namespace
}  // namespace hip::port
