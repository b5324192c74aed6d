// firmware/port/stm32f405/selftest/main.cpp: the self-test image. Boots like the firmware (clock
// tree, log, watchdog, bxCAN, 1 kHz tick), then runs SelfTest<float> (selftest_scenario.hpp): the
// tick interrupt runs the cycle under test (timed with SysTick) and feeds the watchdog; the main
// loop plays the world, advancing the plant stand-in by one period with the cycle's torques,
// printing a record every kRecordEvery steps. The two alternate in lockstep through one flag, so
// the results do not depend on how long the plant takes: a tick that finds the plant not yet
// advanced skips (counted as plant_waits; QEMU's emulated float is slow) and the next one runs.
// At the end the image prints the timing and ends the emulation through semihosting.
// QEMU models no RCC, so the clock tree falls back to HSI (logged) and the tick's reload is set
// for 16 MHz while QEMU's SysTick counts at 168 MHz: the emulated tick comes every ~95 us of
// virtual time. Lockstep makes that harmless; the instruction counts do not depend on it.
//
// Measuring instructions: under QEMU with -icount shift=0 virtual time advances 1 ns per guest
// instruction, and SysTick counts virtual time at QEMU's 168 MHz core clock. Instead of assuming
// that ratio, the image calibrates it: a loop of a known instruction count (2 per iteration) is
// timed with SysTick, which gives instructions per SysTick count; the cycle's count times that is
// instructions_per_cycle. (On a real board the same loop measures cycles per iteration instead,
// so there DWT_CYCCNT, printed as cycles_per_cycle when it runs, is the figure to read.)
#include <atomic>
#include <cstdint>

#include "firmware/port/stm32f405/boards/plain_f405.hpp"
#include "firmware/port/stm32f405/bxcan.hpp"
#include "firmware/port/stm32f405/clock_tree.hpp"
#include "firmware/port/stm32f405/registers.hpp"
#include "firmware/port/stm32f405/selftest/selftest_scenario.hpp"
#include "firmware/port/stm32f405/semihosting.hpp"
#include "firmware/port/stm32f405/startup.hpp"
#include "firmware/port/stm32f405/systick_tick.hpp"
#include "firmware/port/stm32f405/uart_log.hpp"
#include "firmware/port/stm32f405/watchdog.hpp"

namespace {

using namespace hip::port;
using selftest::Record;

struct CycleTiming {
  std::uint32_t ticks_total = 0;
  std::uint32_t ticks_max = 0;
  std::uint32_t max_step = 0;      // the step whose cycle took longest
  std::uint32_t cycles_total = 0;  // DWT_CYCCNT, 0 where not modelled
  std::uint32_t cycles_max = 0;
  std::uint32_t cycles = 0;
  std::uint32_t overruns = 0;      // cycles that did not finish within the tick period
  std::uint32_t plant_waits = 0;   // ticks skipped because the plant had not advanced yet
  std::uint32_t over_target = 0;   // cycles above kTargetInstructions
  std::uint32_t target_ticks = 0;  // kTargetInstructions in SysTick counts (from the calibration)
};

// The target: under a third of the 1 ms budget at 168 MHz.
constexpr std::uint32_t kTargetInstructions = 50'000;

selftest::SelfTest<float> g_test;  // static storage: no heap, built before the tick starts
CycleTiming g_timing;
// Lockstep: true while the cycle's output waits for the plant (main loop), false while the
// plant's new state waits for the cycle (tick).
std::atomic<bool> g_cycle_done{false};

// Runs `iterations` of a two-instruction loop (subs + bne) and returns the SysTick counts taken.
[[gnu::noinline]] std::uint32_t time_loop(std::uint32_t iterations) {
  const std::uint32_t start = tick_counter();
  asm volatile(
      "1: subs %0, %0, #1\n"
      "   bne 1b\n"
      : "+r"(iterations)
      :
      : "cc");
  return start - tick_counter();
}

std::uint32_t dwt_cycles() { return reg(core::kDwtCyccnt); }

// The control cycle as the tick runs it; noinline so its stack use shows in its own .su entry.
[[gnu::noinline]] void control_tick() {
  if (g_cycle_done.load(std::memory_order_acquire) || g_test.done()) {
    // The tick is alive; the world (plant, UART printing) is what is slow. On a board a 115200
    // baud record line takes ~20 ms, longer than the watchdog's timeout.
    ++g_timing.plant_waits;
    feed_watchdog();
    return;
  }
  const std::uint32_t csr = reg(core::kSysTickCsr);  // reading clears COUNTFLAG (this tick's wrap)
  static_cast<void>(csr);
  const std::uint32_t t0 = tick_counter();
  const std::uint32_t c0 = dwt_cycles();
  g_test.run_cycle();
  const std::uint32_t c1 = dwt_cycles();
  const std::uint32_t t1 = tick_counter();
  const bool wrapped = (reg(core::kSysTickCsr) & core::kSysTickCountflag) != 0;
  // SysTick counts down from the reload; one wrap is one period (more would be a lost tick).
  const std::uint32_t ticks = wrapped ? t0 + (tick_reload() + 1) - t1 : t0 - t1;
  if (wrapped) ++g_timing.overruns;
  if (ticks > g_timing.target_ticks) ++g_timing.over_target;
  g_timing.ticks_total += ticks;
  if (ticks > g_timing.ticks_max) {
    g_timing.ticks_max = ticks;
    g_timing.max_step = g_test.step();
  }
  g_timing.cycles_total += c1 - c0;
  if (c1 - c0 > g_timing.cycles_max) g_timing.cycles_max = c1 - c0;
  ++g_timing.cycles;
  feed_watchdog();
  g_cycle_done.store(true, std::memory_order_release);
}

void print_vec(const char* name, const selftest::Vec3<float>& v) {
  log::put(' ');
  log::put(name);
  log::put('=');
  for (int i = 0; i < 3; ++i) {
    if (i) log::put(',');
    log::put_float_bits(v(i));
  }
}

void print_record(const Record<float>& r) {
  log::put("selftest: record step=");
  log::put_u32(r.step);
  print_vec("theta", r.theta);
  print_vec("q", r.q);
  print_vec("tau", r.tau);
  log::put(" max_err=");
  log::put_float_bits(r.max_tracking_error);
  log::put(" faults=");
  log::put_u32(r.cycle_faults);
  log::put(" (theta0=");
  log::put_fixed(r.theta(0), 6);
  log::put(" rad, max_err=");
  log::put_fixed(r.max_tracking_error * 1e6f, 1);
  log::line(" urad)");
}

}  // namespace

extern "C" [[noreturn]] void hip_port_halt(int code) {
  log::put("selftest: halt code=");
  log::put_i32(code);
  log::put('\n');
  log::flush_polled();
  semihosting::exit(code == 0 ? 1 : code);  // returning from main is not success either
}

extern "C" int hip_image_main() {
  const ClockResult clk = configure_clock_tree();
  // QEMU's netduinoplus2 connects its first -serial to USART1: the plain board's console.
  log::init(clk.rates, boards::plain_f405.console);
  log::line("hipjoint stm32f405 self-test");
  log::put("clock: sysclk=");
  log::put_u32(clk.rates.sysclk_hz);
  log::put(" apb1=");
  log::put_u32(clk.rates.apb1_hz);
  log::put(" apb2=");
  log::put_u32(clk.rates.apb2_hz);
  log::put(" fault=");
  log::put(clock_fault_name(clk.final_fault).data());
  log::put(" first_fault=");
  log::line(clock_fault_name(clk.first_fault).data());

  // DWT cycle counter where the core has one (QEMU does not model the DWT: reads stay 0).
  reg(core::kDemcr) |= core::kDemcrTrcena;
  reg(core::kDwtCyccnt) = 0;
  reg(core::kDwtCtrl) |= core::kDwtCtrlCyccntena;

  // Calibrate instructions per SysTick count with the counter free-running (no interrupt).
  reg(core::kSysTickCsr) = 0;
  reg(core::kSysTickRvr) = 0x00FFFFFFu;
  reg(core::kSysTickCvr) = 0;
  reg(core::kSysTickCsr) = core::kSysTickEnable | core::kSysTickClkCpu;
  constexpr std::uint32_t kShort = 20'000, kLong = 220'000;
  const std::uint32_t t_short = time_loop(kShort);
  const std::uint32_t t_long = time_loop(kLong);
  const std::uint32_t calib_ticks = t_long - t_short;
  const std::uint32_t calib_insns = 2 * (kLong - kShort);
  log::put("calibration: loop_instructions=");
  log::put_u32(calib_insns);
  log::put(" systick_counts=");
  log::put_u32(calib_ticks);
  log::put('\n');

  g_timing.target_ticks =
      static_cast<std::uint32_t>(std::uint64_t{kTargetInstructions} * calib_ticks / calib_insns);

  const bool wdg = start_watchdog(20);
  log::put("watchdog: iwdg timeout_ms=20 ");
  log::line(wdg ? "started" : "started (update flags never cleared)");

  static SysTickClock clock;
  static BxCan can(clock);
  const CanInitStatus cs = can.init(clk.rates, boards::plain_f405.can);
  const CanBitTiming& bt = can.bit_timing();
  log::put("can: bxcan1 init=");
  log::put(can_init_status_name(cs).data());
  log::put(" prescaler=");
  log::put_u32(bt.prescaler);
  log::put(" bs1=");
  log::put_u32(bt.bs1);
  log::put(" bs2=");
  log::put_u32(bt.bs2);
  log::put(" sample_point_permille=");
  log::put_u32(bt.sample_point_permille);
  log::put('\n');

  log::put("selftest: start steps=");
  log::put_u32(selftest::kSteps);
  log::put(" record_every=");
  log::put_u32(selftest::kRecordEvery);
  log::put('\n');
  start_tick(clk.rates.hclk_hz, 1000, control_tick);

  while (!g_test.done()) {
    while (!g_cycle_done.load(std::memory_order_acquire)) asm volatile("wfi");
    const bool record_due = g_test.advance_plant();
    g_cycle_done.store(false, std::memory_order_release);
    if (record_due) print_record(g_test.record());
  }
  stop_tick();

  log::put("selftest: done steps=");
  log::put_u32(g_test.step());
  log::put(" plant_status=");
  log::put(hip::model::kin_status_name(g_test.plant_status()).data());
  log::put(" overruns=");
  log::put_u32(g_timing.overruns);
  log::put(" plant_waits=");
  log::put_u32(g_timing.plant_waits);
  log::put('\n');
  log::put("timing: cycles=");
  log::put_u32(g_timing.cycles);
  log::put(" systick_counts_total=");
  log::put_u32(g_timing.ticks_total);
  log::put(" systick_counts_max=");
  log::put_u32(g_timing.ticks_max);
  log::put(" dwt_cycles_total=");
  log::put_u32(g_timing.cycles_total);
  log::put('\n');
  // instructions per cycle = counts per cycle * (calibration instructions / calibration counts).
  if (calib_ticks != 0 && g_timing.cycles != 0) {
    const std::uint64_t mean = (std::uint64_t{g_timing.ticks_total} * calib_insns) /
                               (std::uint64_t{calib_ticks} * g_timing.cycles);
    const std::uint64_t worst = (std::uint64_t{g_timing.ticks_max} * calib_insns) / calib_ticks;
    log::put("instructions_per_cycle=");
    log::put_u32(static_cast<std::uint32_t>(mean));
    log::put('\n');
    log::put("instructions_per_cycle_max=");
    log::put_u32(static_cast<std::uint32_t>(worst));
    log::put(" at_step=");
    log::put_u32(g_timing.max_step);
    log::put('\n');
    log::put("cycles_over_");
    log::put_u32(kTargetInstructions);
    log::put("_instructions=");
    log::put_u32(g_timing.over_target);
    log::put('\n');
  }
  if (g_timing.cycles_total != 0) {
    log::put("cycles_per_cycle=");
    log::put_u32(g_timing.cycles_total / g_timing.cycles);
    log::put('\n');
  }
  log::put("stack: high_water_bytes=");
  log::put_u32(stack_high_water_bytes());
  log::put(" of ");
  log::put_u32(stack_size_bytes());
  log::put('\n');
  log::line("selftest: end");
  log::flush_polled();
  semihosting::exit(0);
}
