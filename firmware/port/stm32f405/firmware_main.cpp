// firmware/port/stm32f405/firmware_main.cpp: the production image, what a user flashes: the
// controller node (firmware/app/controller_node.hpp: the CANopen master of the three drives, the
// control core in float, the host server and telemetry) on CAN1 at 1 Mbit/s, cycled by the 1 kHz
// SysTick through the main loop (main_loop.hpp), with the IWDG fed by each pass. Built once per
// board (HIP_MCU_BOARD names a boards::* definition, board.hpp). The same node runs on Linux as
// hip-firmware (firmware/port/linux/main.cpp).
//
// Start-up, in this order: the board's pins to their safe levels (a gate driver's enable held low
// before anything else runs), the clock tree, the console, CAN, the parameter record from flash
// (flash_param_storage.hpp; no record: the paper's compiled-in parameters; a refused record: those
// too, with motion locked, firmware/app/param_service.hpp), the node, the tick; the watchdog
// last, after every bounded start-up wait, so that a board with no crystal or no CAN transceiver
// boots (and says so on the console) instead of resetting in a loop.
// Under QEMU (tests/mcu/run_qemu_firmware.py) the STM32's CAN is not modelled: bxCAN init times out
// (logged), the master finds no drives and the node keeps cycling in configuring. The closed-loop
// emulation image (HIP_MCU_CAN_SEMIHOSTING, tests/mcu/run_qemu_closed_loop.py) is these sources
// with only the CAN driver exchanged for semihosting_can.hpp.
#include <cstdint>

#include "firmware/app/controller_node.hpp"
#include "firmware/app/node_config.hpp"
#include "firmware/model/default_parameters.hpp"
#include "firmware/port/stm32f405/boards/all.hpp"
#include "firmware/port/stm32f405/bxcan.hpp"
#include "firmware/port/stm32f405/clock_tree.hpp"
#include "firmware/port/stm32f405/flash_param_storage.hpp"
#include "firmware/port/stm32f405/gpio.hpp"
#include "firmware/port/stm32f405/main_loop.hpp"
#include "firmware/port/stm32f405/semihosting_can.hpp"
#include "firmware/port/stm32f405/systick_tick.hpp"
#include "firmware/port/stm32f405/uart_log.hpp"
#include "firmware/port/stm32f405/watchdog_budget.hpp"

#if !defined(HIP_MCU_BOARD)
#error "HIP_MCU_BOARD must name a board of firmware/port/stm32f405/boards (set by CMake)"
#endif

namespace {

using namespace hip;
using namespace hip::port;

constexpr const Board& kBoard = boards::HIP_MCU_BOARD;

}  // namespace

extern "C" int hip_image_main() {
  gpio::apply_board(kBoard);
  const ClockResult clk = configure_clock_tree(kBoard.hse_hz);
  log::init(clk.rates, kBoard.console);
  log::line("hipjoint stm32f405 firmware");
  log::put("board: ");
  log::put(kBoard.name);
  log::put(" console=");
  log::put(kBoard.console.name);
  for (const HeldPin& h : kBoard.held) {
    log::put(' ');
    log::put(h.name);
    log::put(h.level == Level::kLow ? "=low" : "=high");
  }
  log::put('\n');
  log::put("clock: sysclk=");
  log::put_u32(clk.rates.sysclk_hz);
  log::put(" fault=");
  log::line(clock_fault_name(clk.final_fault).data());

  static SysTickClock clock;
#if defined(HIP_MCU_CAN_SEMIHOSTING)
  // The closed-loop emulation image: CAN through the host bridge (semihosting_can.hpp).
  static SemihostingCan can(clock);
  log::put("can: semihosting bridge=");
  log::line(can.open() ? "open" : "none");
#else
  static BxCan can(clock);
  const CanInitStatus cs = can.init(clk.rates, kBoard.can);
  log::put("can: bxcan1 init=");
  log::line(can_init_status_name(cs).data());
#endif

  // The stored record's parameters, or the paper's (direct drive, default_parameters.hpp): the
  // node's controller is built from them in float (app::Real). Static storage: no heap, built once.
  // Each static is initialised from the call's result directly (guaranteed copy elision): assigning
  // it instead puts a temporary on the 8 KB stack, and NodeConfig with its homing plans is a large
  // part of that stack.
  static FlashParamStorage param_flash;
  static app::BootParameters boot =
      app::boot_parameters(&param_flash, model::default_parameters<double>());
  static char boot_text[200];
  log::line(app::boot_line(boot, boot_text).data());
  static app::NodeConfig node_cfg = app::make_node_config(boot.params);
#if defined(HIP_MCU_CAN_SEMIHOSTING)
  // The closed-loop emulation's plant powers up at the home pose (the known-pose setting).
  node_cfg.offsets_known = app::offsets_known_at_power_up(boot.params, true);
#else
  // Production: homing required unless the record (or the compiled-in rig) has absolute encoders.
  node_cfg.offsets_known = app::offsets_known_at_power_up(boot.params, false);
#endif
  log::line(node_cfg.offsets_known
                ? "homing: zero offsets known at power-up"
                : "homing: required (incremental encoders): motion refused until homed");
  static app::ControllerNode node(can, clock, node_cfg);
  node.attach_params(&param_flash, boot.motion_locked);
  static MainLoop loop(node, clock, kBoard);
  const app::NodeConfig& cfg = node.config();
  log::put("node: period_us=");
  log::put_u32(static_cast<std::uint32_t>(cfg.period / 1000));
  log::put(" collect_offset_us=");
  log::put_u32(static_cast<std::uint32_t>(cfg.collect_offset / 1000));
  log::put(" sizeof_node=");
  log::put_u32(static_cast<std::uint32_t>(sizeof(app::ControllerNode)));
  log::put('\n');

  start_tick(clk.rates.hclk_hz, static_cast<std::uint32_t>(1'000'000'000 / cfg.period),
             MainLoop::on_tick);
  // The node's nanoseconds are ticks of this reload (SysTickClock): what turns its timing
  // figures into core cycles on a board, or into instructions under QEMU's icount.
  log::put("tick: hclk=");
  log::put_u32(clk.rates.hclk_hz);
  log::put(" reload=");
  log::put_u32(tick_reload());
  log::put('\n');

  const bool wdg = start_watchdog(kWatchdogTimeoutMs);
  log::put("watchdog: iwdg timeout_ms=");
  log::put_u32(kWatchdogTimeoutMs);
  log::put(" shortest_us=");
  log::put_u32(kShortestWatchdogUs);
  log::put(" feed_gap_budget_us=");
  log::put_u32(kFeedGapBudgetUs);
  log::put(" log_budget_us=");
  log::put_u32(kLogBudgetUs);
  log::line(wdg ? " started" : " started (flags never cleared)");

  loop.start();
  for (;;) loop.run_once();
}
