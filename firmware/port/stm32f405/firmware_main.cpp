// firmware/port/stm32f405/firmware_main.cpp: the production image, what a user flashes: the
// controller node (firmware/app/controller_node.hpp: the CANopen master of the three drives, the
// control core in float, the host server and telemetry) on CAN1 at 1 Mbit/s, cycled by the 1 kHz
// SysTick, with the IWDG fed by the cycle. The same node runs on Linux as hip-firmware
// (firmware/port/linux/main.cpp); this file only does what the Linux main does with threads and
// sockets: boot the chip, wait for each tick, begin the cycle (SYNC), finish it at the collect
// deadline (TPDOs, control step, RPDOs, host frames).
//
// The cycle runs in the main loop, woken by the tick interrupt (WFI), not in the interrupt itself:
// finish_cycle waits for the TPDOs until the collect deadline, and the CAN interrupts (higher
// priority, bxcan.hpp) fill the receive ring meanwhile. A tick that comes while a cycle still runs
// is counted and passed to the node as missed (as hal::PeriodicTicker does on Linux), which the
// supervisor's overrun check sees.
//
// Log (USART1, 115200 baud, blocking: a line takes ~8 ms on a board): the boot, every mode change,
// every new fault, and an alive line every kAliveEvery cycles with the node's timing, so that
// logging costs at most one late cycle per line. Under QEMU (tests/mcu/run_qemu_firmware.py) the
// STM32's CAN is not modelled: bxCAN init times out (logged), the master finds no drives and the
// node keeps cycling in configuring, which is what the emulation can show: boot, the node's
// cycle, no heap, the stack, the cost of an idle cycle.
#include <atomic>
#include <cstdint>

#include "firmware/app/controller_node.hpp"
#include "firmware/app/node_config.hpp"
#include "firmware/model/default_parameters.hpp"
#include "firmware/port/stm32f405/bxcan.hpp"
#include "firmware/port/stm32f405/clock_tree.hpp"
#include "firmware/port/stm32f405/startup.hpp"
#include "firmware/port/stm32f405/systick_tick.hpp"
#include "firmware/port/stm32f405/uart_log.hpp"
#include "firmware/port/stm32f405/watchdog.hpp"

namespace {

using namespace hip;
using namespace hip::port;

constexpr std::uint32_t kAliveEvery = 10'000;  // cycles between alive lines (10 s at 1 kHz)

std::atomic<std::uint32_t> g_ticks{0};  // incremented by the tick, consumed by the main loop

void on_tick() { g_ticks.fetch_add(1, std::memory_order_release); }

void put_sv(std::string_view s) {
  for (char c : s) log::put(c);
}

void log_mode(const app::ControllerNode& node, hal::Nanos now) {
  log::put("firmware: mode ");
  put_sv(control::mode_name(node.controller().mode()));
  log::put(" at ");
  log::put_u32(static_cast<std::uint32_t>(now / 1'000'000));
  log::put(" ms, master ");
  put_sv(canopen::master_phase_name(node.master().phase()));
  log::put('\n');
}

void log_alive(const app::ControllerNode& node, std::uint32_t cycles, std::uint32_t missed) {
  const auto& timing = node.controller().timing();
  log::put("firmware: alive cycles=");
  log::put_u32(cycles);
  log::put(" missed_ticks=");
  log::put_u32(missed);
  log::put(" mode=");
  put_sv(control::mode_name(node.controller().mode()));
  log::put(" master=");
  put_sv(canopen::master_phase_name(node.master().phase()));
  for (std::size_t s = 0; s < control::kTimingStageCount; ++s) {
    const auto stage = static_cast<control::TimingStage>(s);
    log::put(' ');
    put_sv(control::timing_stage_name(stage));
    log::put("_ns_mean=");
    log::put_u32(static_cast<std::uint32_t>(timing.stage(stage).mean()));
    log::put(' ');
    put_sv(control::timing_stage_name(stage));
    log::put("_ns_max=");
    log::put_u32(static_cast<std::uint32_t>(timing.stage(stage).max()));
  }
  log::put(" stack_high_water_bytes=");
  log::put_u32(stack_high_water_bytes());
  log::put('\n');
}

}  // namespace

extern "C" int hip_image_main() {
  const ClockResult clk = configure_clock_tree();
  log::init(clk.rates);
  log::line("hipjoint stm32f405 firmware");
  log::put("clock: sysclk=");
  log::put_u32(clk.rates.sysclk_hz);
  log::put(" fault=");
  log::line(clock_fault_name(clk.final_fault).data());

  const bool wdg = start_watchdog(20);
  log::line(wdg ? "watchdog: iwdg timeout_ms=20 started" : "watchdog: iwdg timeout_ms=20 started (flags never cleared)");

  static SysTickClock clock;
  static BxCan can(clock);
  const CanInitStatus cs = can.init(clk.rates, BxCan::kDefaultBitrate);
  log::put("can: bxcan1 init=");
  log::line(can_init_status_name(cs).data());

  // The paper's parameters, direct drive (firmware/model/default_parameters.hpp): the node's
  // controller is built from them in float (app::Real). Static storage: no heap, built once.
  static app::ControllerNode node(can, clock, app::make_node_config(model::default_parameters<double>()));
  const app::NodeConfig& cfg = node.config();
  log::put("node: period_us=");
  log::put_u32(static_cast<std::uint32_t>(cfg.period / 1000));
  log::put(" collect_offset_us=");
  log::put_u32(static_cast<std::uint32_t>(cfg.collect_offset / 1000));
  log::put(" sizeof_node=");
  log::put_u32(static_cast<std::uint32_t>(sizeof(app::ControllerNode)));
  log::put('\n');

  start_tick(clk.rates.hclk_hz, static_cast<std::uint32_t>(1'000'000'000 / cfg.period), on_tick);
  // The node's nanoseconds are ticks of this reload (SysTickClock): what turns its timing
  // figures into core cycles on a board, or into instructions under QEMU's icount.
  log::put("tick: hclk=");
  log::put_u32(clk.rates.hclk_hz);
  log::put(" reload=");
  log::put_u32(tick_reload());
  log::put('\n');
  node.start(clock.now());
  control::Mode last_mode = node.controller().mode();
  std::uint32_t cycles = 0, missed_total = 0;
  for (;;) {
    while (g_ticks.load(std::memory_order_acquire) == 0) asm volatile("wfi");
    const std::uint32_t ticks = g_ticks.exchange(0, std::memory_order_acq_rel);
    const std::uint32_t missed = ticks - 1;  // ticks that came while the last cycle still ran
    missed_total += missed;
    const hal::Nanos now = clock.now();
    node.begin_cycle(now, missed);
    node.finish_cycle(clock.now(), now + cfg.collect_offset);
    feed_watchdog();
    ++cycles;
    if (node.controller().mode() != last_mode) {
      last_mode = node.controller().mode();
      log_mode(node, now);
    }
    if (node.output().new_fault) {
      const auto& sup = node.controller().supervisor();
      log::put("firmware: fault ");
      put_sv(control::fault_name(sup.fault(sup.count() - 1).code));
      log::put('\n');
    }
    if (cycles % kAliveEvery == 0) log_alive(node, cycles, missed_total);
  }
}
