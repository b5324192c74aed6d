// firmware/app/controller_node.hpp: the controller node, the firmware a user flashes minus its
// port: the CANopen master, the control core, the host protocol server and the telemetry ring,
// bound into the 1 kHz cycle of docs/DESIGN.md section 2. No heap after construction, no
// exceptions, no I/O, no clock reads except the injected hal::Clock used to time the stages;
// `now` is passed in, so the same node runs in real time (firmware/port/linux) and
// single-threaded in lockstep with the simulator.
//
// The cycle, in two phases (so a lockstep runner can move the bus, drives and plant in between):
//   node.begin_cycle(now);              // t = k * period: late frames drained, SYNC sent
//   ... real time: nothing (the drives answer on their own); lockstep: the runner advances the
//       bus, the drives and the plant in virtual time up to the collect point ...
//   node.finish_cycle(now, deadline);   // TPDOs collected until `deadline` (<= now: poll), then
//                                       // feedback -> Controller::step -> targets -> RPDOs ->
//                                       // SDO work -> host stage (decode host frames, replies,
//                                       // one status frame) -> telemetry -> timing
// Host frames and SDO traffic are served after the cyclic work, never before it: the master's
// reception diverts host frames into a queue (host_frame_tap.hpp) that only the host stage reads.
// The host stage's one frame steps aside in a period that carries a heartbeat or an event-timer
// PDO (event_traffic.hpp), so that no period holds more than the cyclic exchange and one frame.
//
// Timing (fed to the controller's CycleTiming one cycle late, as TimingInput says): receive =
// the `now` given to begin_cycle (a clock read just before the call) -> TPDOs collected (includes
// the wait for them), control = the step,
// transmit = targets + end_cycle, host = the host stage; period = start(k) - start(k-1) with
// start = the `now` given to begin_cycle; a deadline miss is a cycle whose work ended more than
// deadline_budget after its start, or ticks the port reports as skipped. A miss is the
// controller's overrun input (its supervisor faults after overrun_cycles in a row).
//
// Fault reset: a host fault reset first resets the drives that are in Fault (CiA 402 fault reset
// edge through the master) and reaches the control core only once none is left in Fault (or
// after reset_drive_timeout): the core's supervisor latches drive_status_fault again at once if
// a drive still shows Fault when its faults are cleared, so the drives must go first. Meanwhile
// other commands wait; an emergency stop still goes through.
//
// Shutdown (request_shutdown): the drives are told to disable (power stage off) whatever the
// controller asks, with zero torque, and the core is told (ControllerInput::shutdown) so that it
// goes to ready at once, even from a motion, and does not take the drives' disable for a fault
// (it used to get a stop, whose ramp outlasted the disable: drive_lost_enable latched); once every
// drive's statusword confirms it (or after shutdown_cycles), NMT enter pre-operational goes to all
// nodes and shutdown_done() is true.
#pragma once

#include <array>
#include <cstdint>

#include "firmware/app/capture_service.hpp"
#include "firmware/app/drive_binding.hpp"
#include "firmware/app/event_traffic.hpp"
#include "firmware/app/homing_sequence.hpp"
#include "firmware/app/host_frame_tap.hpp"
#include "firmware/app/host_server.hpp"
#include "firmware/app/node_config.hpp"
#include "firmware/app/param_service.hpp"
#include "firmware/app/real.hpp"
#include "firmware/canopen/bus_load.hpp"
#include "firmware/canopen/canopen_master.hpp"
#include "firmware/control/controller.hpp"
#include "firmware/control/telemetry_ring.hpp"
#include "hal/can.hpp"
#include "hal/clock.hpp"

namespace hip::app {

inline constexpr std::size_t kTableSamples = 1024;
// Records of the telemetry ring: on Linux > 1 s at 1 kHz (hip-firmware drains it into its CSV);
// on the MCU, where nothing drains it and 1024 records of 176 B would take more than its 128 KB of
// SRAM, the newest 64 (HIP_APP_SMALL_RAM, set for the cross build).
#if defined(HIP_APP_SMALL_RAM)
inline constexpr std::size_t kTelemetryCapacity = 64;
#else
inline constexpr std::size_t kTelemetryCapacity = 1024;
#endif

enum class ShutdownState : std::uint8_t { kRunning, kDisabling, kDone };

struct NodeCounters {
  std::uint64_t cycles = 0;
  std::uint64_t deadline_misses = 0;
  std::uint64_t missed_ticks = 0;
  std::uint64_t host_send_failures = 0;
  std::uint64_t gain_changes = 0;
};

class ControllerNode {
 public:
  using Ctl = control::Controller<Real, kTableSamples>;
  using Telemetry = control::TelemetryRing<control::TelemetryRecord<Real>, kTelemetryCapacity>;

  ControllerNode(hal::CanBus& bus, const hal::Clock& clock, const NodeConfig& cfg) noexcept;
  ControllerNode(const ControllerNode&) = delete;
  ControllerNode& operator=(const ControllerNode&) = delete;

  void start(hal::Nanos now) noexcept;
  // missed_ticks: whole periods the port's ticker skipped before this cycle (counted as misses).
  void begin_cycle(hal::Nanos now, std::uint32_t missed_ticks = 0) noexcept;
  void finish_cycle(hal::Nanos now, hal::Nanos collect_deadline) noexcept;

  // A host frame from a local host (the port's scripted session) rather than the bus: decoded in
  // the host stage exactly like one received; its reply still goes out on the bus.
  bool local_host_frame(const hal::CanFrame& f) noexcept { return tap_.host_frames().push(f); }

  void request_shutdown(hal::Nanos now) noexcept;
  ShutdownState shutdown_state() const noexcept { return shutdown_; }
  bool shutdown_done() const noexcept { return shutdown_ == ShutdownState::kDone; }
  bool shutdown_confirmed() const noexcept { return shutdown_confirmed_; }

  const NodeConfig& config() const noexcept { return cfg_; }
  canopen::CanopenMaster& master() noexcept { return master_; }
  const canopen::CanopenMaster& master() const noexcept { return master_; }
  const Ctl& controller() const noexcept { return controller_; }
  // Outside the cycle only (the table is read by a running table motion: the core refuses then).
  control::TableLoadResult load_table(std::string_view text) noexcept {
    return controller_.load_table(text);
  }
  const control::ControllerOutput<Real>& output() const noexcept { return out_; }
  // Outside the cycle: a step of the held pose (Controller::step_hold_to; the step response).
  control::Refusal step_hold_to(const model::Vec3<Real>& theta) noexcept {
    return controller_.step_hold_to(theta);
  }
  Telemetry& telemetry() noexcept { return telemetry_; }
  const HostServer& host() const noexcept { return host_; }
  const StatusSnapshot& status() const noexcept { return snapshot_; }
  // The configuration's computed figures (bus_load.hpp): cyclic worst case, with host traffic,
  // and their start-up line for the log.
  const canopen::BusLoad& bus_load() const noexcept { return bus_load_; }
  std::size_t describe_bus_load(std::span<char> out) const noexcept {
    return canopen::format_bus_load(bus_load_input_, bus_load_, out);
  }
  const NodeCounters& counters() const noexcept { return counters_; }
  bool jog_running() const noexcept { return jog_running_; }
  // The parameter record's storage and what boot found (param_service.hpp): before start().
  void attach_params(ParamStorage* storage, bool motion_locked) noexcept {
    params_.attach(storage, motion_locked);
  }
  const ParamService& params() const noexcept { return params_; }
  const HomingSequence& homing() const noexcept { return homing_; }
  const CaptureService& capture() const noexcept { return capture_; }

 private:
  // The stages after the step take the cycle's first fault from finish_cycle (first_fault).
  void host_stage(hal::Nanos now, const control::FaultRecord& first) noexcept;
  // The stages of finish_cycle, in order (controller_node.cpp).
  void step_inputs(hal::Nanos now) noexcept;
  void answer_host(hal::Nanos now, control::FaultCode fault) noexcept;
  void send_targets(hal::Nanos now) noexcept;
  void record_timing(hal::Nanos t_collected, hal::Nanos t_stepped, hal::Nanos t_sent,
                     hal::Nanos t_end) noexcept;
  void apply_gain(const GainRequest& g, control::FaultCode fault) noexcept;
  std::uint32_t gain_in_force(const GainRequest& g) const noexcept;
  void fill_snapshot(hal::Nanos now, const control::FaultRecord& first) noexcept;
  void shutdown_step() noexcept;
  void homing_inputs() noexcept;
  void homing_step(hal::Nanos now) noexcept;

  NodeConfig cfg_;
  const hal::Clock* clock_;
  HostFrameTap tap_;
  EventTrafficForecast forecast_;
  TrafficObservingBus observed_;  // the master's frames, shown to forecast_
  canopen::CanopenMaster master_;
  Ctl controller_;
  HostServer host_;
  ParamService params_;
  CaptureService capture_{};
  DriveBinding binding_{};
  HomingSequence homing_{};
  bool offsets_known_ = true;
  std::array<std::uint32_t, 3>
      reboots_seen_{};  // the drives' reboot counts the offsets are valid for
  control::Mode homing_last_mode_ = control::Mode::kBoot;
  Telemetry telemetry_{};
  control::ControllerInput<Real> in_{};
  control::ControllerOutput<Real> out_{};
  StatusSnapshot snapshot_{};
  canopen::BusLoadInput bus_load_input_{};  // the configuration's (canopen::bus_load_input)
  canopen::BusLoad bus_load_{};
  NodeCounters counters_{};

  control::TimingInput last_timing_{};
  bool last_missed_ = false;
  bool have_start_ = false;
  hal::Nanos cycle_start_ = 0, prev_start_ = 0;
  hal::Nanos t_begin_ = 0;
  std::uint32_t missed_ticks_ = 0;
  bool jog_running_ = false;
  bool host_sent_last_ = false;  // the last period had a host frame (the torque probe's cadence)
  std::uint32_t jog_gap_cycles_ = 200;  // the keepalive timeout in periods (jog_stream_guard.hpp)
  bool motion_running_ = false;
  bool reset_pending_ = false;
  control::HostCommand<Real> reset_command_{};
  hal::Nanos reset_since_ = 0;
  hal::Nanos motion_start_ = 0;

  ShutdownState shutdown_ = ShutdownState::kRunning;
  int shutdown_cycles_ = 0;
  bool shutdown_confirmed_ = false;
};

}  // namespace hip::app
