// firmware/port/stm32f405/main_loop.cpp: the pass (main_loop.hpp) and its log lines.
#include "firmware/port/stm32f405/main_loop.hpp"

#include <atomic>
#include <cmath>

#include "firmware/app/host_protocol.hpp"
#include "firmware/port/stm32f405/gpio.hpp"
#include "firmware/port/stm32f405/registers.hpp"
#include "firmware/port/stm32f405/startup.hpp"
#include "firmware/port/stm32f405/uart_log.hpp"
#include "firmware/port/stm32f405/watchdog.hpp"

namespace hip::port {
namespace {

std::atomic<std::uint32_t> g_ticks{0};  // incremented by the tick, consumed by the pass

hal::CanFrame estop_command() {
  return app::host::command_frame(app::host::Command::kEmergencyStop);
}

std::uint32_t to_us(hal::Nanos ns) { return static_cast<std::uint32_t>(ns / 1000); }

}  // namespace

MainLoop::MainLoop(app::ControllerNode& node, const hal::Clock& clock, const Board& board) noexcept
    : node_(node), clock_(clock), board_(board), estop_frame_(estop_command()) {}

void MainLoop::on_tick() noexcept { g_ticks.fetch_add(1, std::memory_order_release); }

void MainLoop::start() noexcept {
  node_.start(clock_.now());
  last_mode_ = node_.controller().mode();
  feed_watchdog();
  last_feed_ = clock_.now();
}

void MainLoop::run_once() noexcept {
  while (g_ticks.load(std::memory_order_acquire) == 0) wait_for_interrupt();
  const std::uint32_t ticks = g_ticks.exchange(0, std::memory_order_acq_rel);
  const std::uint32_t missed = ticks - 1;  // ticks that came while the last pass still ran
  stats_.missed_ticks += missed;
  const hal::Nanos now = clock_.now();
  const bool planning = node_.controller().planning();
  node_.begin_cycle(now, missed);
  node_.finish_cycle(clock_.now(), now + node_.config().collect_offset);
  feed_watchdog();
  const hal::Nanos fed = clock_.now();
  track_motion(node_.controller().mode(), fed - now);
  if (fed - last_feed_ > stats_.feed_gap_max) stats_.feed_gap_max = fed - last_feed_;
  last_feed_ = fed;
  ++stats_.passes;
  after_feed(now);
  const hal::Nanos end = clock_.now();
  const hal::Nanos spent = end - fed;
  stats_.log_total += spent;
  if (spent > stats_.log_max) stats_.log_max = spent;
  budget_.add(
      CycleBudget::kind_of(node_.controller().mode(), planning || node_.controller().planning()),
      end - now);
  if (moving_) sample_motion_error();
}

void MainLoop::after_feed(hal::Nanos cycle_start) noexcept {
  const bool estop = board_.estop.present && estop_.update(gpio::estop_active(board_));
  if (estop && (!estop_was_active_ || stats_.passes - estop_since_ >= kEstopRepeat)) {
    if (!estop_was_active_) log::line("firmware: e-stop input active");
    estop_since_ = stats_.passes;
    if (node_.local_host_frame(estop_frame_)) ++stats_.estop_frames;
  }
  estop_was_active_ = estop;
  // LED: blinks at 1 Hz while the node runs, steady on in fault.
  const control::Mode mode = node_.controller().mode();
  gpio::set_status_led(board_, mode == control::Mode::kFault || (stats_.passes / 500) % 2 == 0);

  if (mode != last_mode_) {
    last_mode_ = mode;
    log::put("firmware: mode ");
    log::put(control::mode_name(mode));
    log::put(" at ");
    log::put_u32(static_cast<std::uint32_t>(cycle_start / 1'000'000));
    log::put(" ms, master ");
    log::put(canopen::master_phase_name(node_.master().phase()));
    log::put('\n');
    if (mode == control::Mode::kReady &&
        budget_.kind(static_cast<std::size_t>(control::Mode::kEnabled)).passes > 0)
      log_budget();
  }
  if (node_.output().new_fault) {
    const auto& sup = node_.controller().supervisor();
    log::put("firmware: fault ");
    log::put(control::fault_name(sup.fault(sup.count() - 1).code));
    log::put('\n');
  }
  if (stats_.passes % kAliveEvery == 0) log_alive();
}

void MainLoop::track_motion(control::Mode mode, hal::Nanos cycle_cost) noexcept {
  const bool moving = mode == control::Mode::kMoving;
  if (moving && !moving_) {
    motion_ = MotionStats{};
    motion_.missed_ticks_at_start = stats_.missed_ticks;
    motion_.log_at_start = stats_.log_total;
    motion_.log_interrupt_counts_at_start = log::counters().interrupt_counts;
    repaint_stack();
  }
  if (moving) {
    ++motion_.cycles;
    motion_.cycle_total += cycle_cost;
    if (cycle_cost > motion_.cycle_max) motion_.cycle_max = cycle_cost;
  }
  if (!moving && moving_) log_motion();
  moving_ = moving;
}

// The snapshot stays as the pass left it until the next pass's step: the same error the pass's
// pose frame would carry.
void MainLoop::sample_motion_error() noexcept {
  const float e = static_cast<float>(node_.status().tracking_error());
  motion_.error_sq_sum += e * e;
  if (e > motion_.error_max) motion_.error_max = e;
}

void MainLoop::log_motion() noexcept {
  constexpr float kDeg = 57.2957795f;
  const float rms =
      motion_.cycles ? std::sqrt(motion_.error_sq_sum / static_cast<float>(motion_.cycles)) : 0.0f;
  log::put("firmware: motion cycles=");
  log::put_u32(motion_.cycles);
  log::put(" rms_error_deg=");
  log::put_fixed(rms * kDeg, 5);
  log::put(" max_error_deg=");
  log::put_fixed(motion_.error_max * kDeg, 5);
  log::put(" cycle_ns_mean=");
  log::put_u32(
      static_cast<std::uint32_t>(motion_.cycles ? motion_.cycle_total / motion_.cycles : 0));
  log::put(" cycle_ns_max=");
  log::put_u32(static_cast<std::uint32_t>(motion_.cycle_max));
  log::put(" stack_high_water_bytes=");
  log::put_u32(stack_high_water_bytes());
  log::put(" missed_ticks=");
  log::put_u32(stats_.missed_ticks - motion_.missed_ticks_at_start);
  log::put(" after_feed_ns_mean=");
  log::put_u32(static_cast<std::uint32_t>(
      motion_.cycles ? (stats_.log_total - motion_.log_at_start) / motion_.cycles : 0));
  log::put(" log_isr_counts=");
  log::put_u32(log::counters().interrupt_counts - motion_.log_interrupt_counts_at_start);
  log::put('\n');
}

void MainLoop::log_budget() noexcept {
  log::put("firmware: cycle budget passes=");
  log::put_u32(budget_.passes());
  log::put(" mean_ns=");
  log::put_u32(budget_.mean_ns());
  log::put(" p99_ns=");
  log::put_u32(budget_.p99_ns());
  log::put(" max_ns=");
  log::put_u32(budget_.max_ns());
  log::put(" worst_mode=");
  log::put(CycleBudget::kind_name(budget_.worst_kind()));
  for (std::size_t k = 0; k < CycleBudget::kKinds; ++k) {
    const CycleBudget::Kind& kind = budget_.kind(k);
    if (kind.passes == 0) continue;
    log::put(' ');
    log::put(CycleBudget::kind_name(k));
    log::put("=");
    log::put_u32(kind.passes);
    log::put('/');
    log::put_u32(static_cast<std::uint32_t>(kind.total_ns / kind.passes));
    log::put('/');
    log::put_u32(kind.max_ns);
  }
  log::put('\n');
}

void MainLoop::log_alive() noexcept {
  const auto& timing = node_.controller().timing();
  log::put("firmware: alive cycles=");
  log::put_u32(stats_.passes);
  log::put(" missed_ticks=");
  log::put_u32(stats_.missed_ticks);
  log::put(" mode=");
  log::put(control::mode_name(node_.controller().mode()));
  log::put(" master=");
  log::put(canopen::master_phase_name(node_.master().phase()));
  for (std::size_t s = 0; s < control::kTimingStageCount; ++s) {
    const auto stage = static_cast<control::TimingStage>(s);
    log::put(' ');
    log::put(control::timing_stage_name(stage));
    log::put("_ns_mean=");
    log::put_u32(static_cast<std::uint32_t>(timing.stage(stage).mean()));
    log::put(' ');
    log::put(control::timing_stage_name(stage));
    log::put("_ns_max=");
    log::put_u32(static_cast<std::uint32_t>(timing.stage(stage).max()));
  }
  log::put(" stack_high_water_bytes=");
  log::put_u32(stack_high_water_bytes());
  log::put(" feed_gap_max_us=");
  log::put_u32(to_us(stats_.feed_gap_max));
  log::put(" log_us_max=");
  log::put_u32(to_us(stats_.log_max));
  log::put(" log_ns_mean=");
  log::put_u32(static_cast<std::uint32_t>(stats_.log_total / stats_.passes));
  const log::Counters& lc = log::counters();
  log::put(" log_lines=");
  log::put_u32(lc.lines_queued);
  log::put(" log_dropped=");
  log::put_u32(lc.lines_dropped);
  log::put(" log_isr_counts=");
  log::put_u32(lc.interrupt_counts);
  log::put('\n');
}

}  // namespace hip::port
