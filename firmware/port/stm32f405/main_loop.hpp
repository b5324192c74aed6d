// firmware/port/stm32f405/main_loop.hpp: the production image's main loop, one pass per tick: sleep
// until the 1 kHz tick (WFI), run the node's cycle (begin: SYNC; finish: TPDOs until the collect
// deadline, control step, RPDOs, host frames), feed the IWDG, then everything else the image does:
// the e-stop input, the status LED, and the log lines (a mode change, a new fault, an alive line
// every kAliveEvery passes), which only go into the log's ring (uart_log.hpp). The budget for a
// pass, feed to feed, is watchdog_budget.hpp; each pass measures its feed gap and its logging, and
// its whole cost goes into the session's distribution (cycle_budget.hpp). The motion statistics'
// tracking error is a probe of the emulated session, not work of the cycle: it is worked out after
// the pass's last stamp, in the time before the next WFI, so that the distribution is the node's.
//
// The cycle runs in thread mode, not in the tick interrupt: finish_cycle waits for the TPDOs until
// the collect deadline, and the CAN interrupts (more urgent, bxcan.hpp) fill the receive ring
// meanwhile. A tick that comes while a cycle still runs is counted and passed to the node as
// missed (as hal::PeriodicTicker does on Linux), which the supervisor's overrun check sees.
//
// The e-stop input (board.hpp), debounced (estop_debounce.hpp), becomes the host protocol's
// emergency stop (the same reaction as hipctl estop), injected as a local
// host frame (ControllerNode::local_host_frame) when the input turns active and again every
// kEstopRepeat passes while it stays active, so a fault reset cannot re-enable a pressed e-stop.
#pragma once

#include <cstdint>

#include "firmware/app/controller_node.hpp"
#include "firmware/port/stm32f405/board.hpp"
#include "firmware/port/stm32f405/cycle_budget.hpp"
#include "firmware/port/stm32f405/estop_debounce.hpp"
#include "hal/can.hpp"
#include "hal/clock.hpp"

namespace hip::port {

// One motion (the controller in moving), logged when it ends: the tracking error the node
// reports (angle between desired and estimated orientation), the cycle's cost from the tick's
// wake-up to the end of finish_cycle, the time after the feeds (logging, e-stop, LED) and in the
// log's TX interrupt, and the stack's high-water mark during the motion (the stack is painted
// again when the motion starts).
struct MotionStats {
  std::uint32_t cycles = 0;
  float error_sq_sum = 0, error_max = 0;  // rad^2, rad
  hal::Nanos cycle_total = 0, cycle_max = 0;
  std::uint32_t missed_ticks_at_start = 0;
  hal::Nanos log_at_start = 0;  // MainLoopStats::log_total then
  std::uint32_t log_interrupt_counts_at_start = 0;
};

struct MainLoopStats {
  std::uint32_t passes = 0;
  std::uint32_t missed_ticks = 0;
  hal::Nanos feed_gap_max = 0;  // feed to feed
  hal::Nanos log_total = 0;     // after the feed: e-stop, LED and log formatting
  hal::Nanos log_max = 0;
  std::uint32_t estop_frames = 0;
};

class MainLoop {
 public:
  static constexpr std::uint32_t kAliveEvery = 10'000;  // passes between alive lines (10 s)
  static constexpr std::uint32_t kEstopRepeat = 100;

  MainLoop(app::ControllerNode& node, const hal::Clock& clock, const Board& board) noexcept;

  // The tick's handler (start_tick): counts the tick for the next pass.
  static void on_tick() noexcept;

  void start() noexcept;     // node.start; the first feed is the reference of the first gap
  void run_once() noexcept;  // one pass
  const MainLoopStats& stats() const noexcept { return stats_; }
  const MotionStats& last_motion() const noexcept { return motion_; }
  const CycleBudget& budget() const noexcept { return budget_; }

 private:
  void after_feed(hal::Nanos cycle_start) noexcept;
  void track_motion(control::Mode mode, hal::Nanos cycle_cost) noexcept;
  void sample_motion_error() noexcept;  // after the pass of a moving cycle
  void log_alive() noexcept;
  void log_motion() noexcept;
  void log_budget() noexcept;

  app::ControllerNode& node_;
  const hal::Clock& clock_;
  const Board& board_;
  hal::CanFrame estop_frame_{};
  EstopDebounce estop_{};
  bool estop_was_active_ = false;
  std::uint32_t estop_since_ = 0;
  control::Mode last_mode_{};
  hal::Nanos last_feed_ = 0;
  MainLoopStats stats_{};
  MotionStats motion_{};
  CycleBudget budget_{};  // every pass's cost, logged on each return to ready from driving
  bool moving_ = false;
};

}  // namespace hip::port
