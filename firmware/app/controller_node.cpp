// firmware/app/controller_node.cpp: see controller_node.hpp for the cycle and its contract.
#include "firmware/app/controller_node.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <type_traits>

#include "firmware/canopen/cia301.hpp"
#include "firmware/canopen/nmt.hpp"
#include "firmware/control/seconds.hpp"

namespace hip::app {
namespace {

// The oldest latched fault after the step (none: code kNone, axis kAllAxes), from the core's
// output: the one place the node reads it, once a cycle (nothing after the step changes it).
control::FaultRecord first_fault(const control::ControllerOutput<Real>& out) noexcept {
  return out.fault_count ? out.faults[0] : control::FaultRecord{};
}

// The core's configuration with the node's period (NodeConfig::period is its one source), set in
// the node's own copy: no NodeConfig temporary (on the MCU's stack it would not fit).
const control::ControllerConfig<Real>& with_node_period(NodeConfig& c) noexcept {
  c.controller.period = c.period;
  return c.controller;
}

}  // namespace

ControllerNode::ControllerNode(hal::CanBus& bus, const hal::Clock& clock,
                               const NodeConfig& cfg) noexcept
    : cfg_(cfg),
      clock_(&clock),
      tap_(bus),
      forecast_(cfg_.period),
      observed_(tap_, clock, forecast_),
      master_(observed_, cfg_.master),
      controller_(with_node_period(cfg_)),
      offsets_known_(cfg_.offsets_known),
      bus_load_input_(
          canopen::bus_load_input(cfg_.master, cfg_.bitrate, cfg_.period, host::kFramesPerPeriod)),
      bus_load_(canopen::cyclic_bus_load(bus_load_input_)) {
  snapshot_.bus_load_pct = static_cast<Real>(bus_load_.with_host_pct);  // fixed: not per cycle
  // The pause in jog frames that ends a stream: the jog's keepalive timeout (jog_stream_guard.hpp).
  // Through 32-bit microseconds: no double and no float to 64-bit conversion on the MCU.
  const auto keepalive_us =
      static_cast<std::uint32_t>(cfg_.controller.jog.keepalive_timeout * Real(1e6));
  jog_gap_cycles_ = static_cast<std::uint32_t>(hal::Nanos(keepalive_us) * 1000 /
                                               std::max<hal::Nanos>(cfg_.period, 1));
  // The non-cyclic frames that come at intervals the configuration fixes (event_traffic.hpp).
  constexpr hal::Nanos kMs = 1'000'000;
  const canopen::DriveConfigParams& dp = cfg_.master.drive_params;
  forecast_.expect(canopen::cob::kHeartbeat + dp.controller_node,
                   kMs * cfg_.master.controller_heartbeat_ms);
  for (std::size_t i = 0; i < cfg_.master.drive_count && i < cfg_.master.drives.size(); ++i) {
    const std::uint32_t node = cfg_.master.drives[i].node;
    forecast_.expect(canopen::cob::kHeartbeat + node, kMs * dp.drive_heartbeat_ms);
    for (std::size_t c = 0; c < dp.layout.tpdo_count && c < dp.layout.tpdo.size(); ++c) {
      const canopen::PdoChannel& ch = dp.layout.tpdo[c];
      if (!ch.cyclic() && ch.event_timer_ms > 0)
        forecast_.expect(canopen::cob::kTpdo1 + 0x100u * (ch.number - 1u) + node,
                         kMs * ch.event_timer_ms);
    }
  }
}

void ControllerNode::start(hal::Nanos now) noexcept { master_.start(now); }

void ControllerNode::begin_cycle(hal::Nanos now, std::uint32_t missed_ticks) noexcept {
  t_begin_ = now;  // the port reads its clock for `now` just before the call
  prev_start_ = cycle_start_;
  cycle_start_ = now;
  missed_ticks_ = missed_ticks;
  master_.begin_cycle(now);
}

void ControllerNode::finish_cycle(hal::Nanos now, hal::Nanos collect_deadline) noexcept {
  ++counters_.cycles;
  master_.collect(now, collect_deadline);
  const hal::Nanos t_collected = clock_->now();
  step_inputs(now);
  controller_.step(in_, out_);
  const hal::Nanos t_stepped = clock_->now();
  const control::FaultRecord fault = first_fault(out_);
  binding_.note_seen(master_);
  answer_host(now, fault.code);
  homing_step(now);
  send_targets(now);
  const hal::Nanos t_sent = clock_->now();
  host_stage(now, fault);
  if (shutdown_ == ShutdownState::kDisabling) shutdown_step();
  const hal::Nanos t_end = clock_->now();
  record_timing(t_collected, t_stepped, t_sent, t_end);
}

// Feedback and command handling: the step's inputs from the master and the host.
void ControllerNode::step_inputs(hal::Nanos now) noexcept {
  // Inputs of the step: feedback, one host command (the e-stop first), the jog setpoint.
  // The step's time is fixed relative to the SYNC (when the drives latched the positions), not the
  // moment the collection ended: the feedforward's lead and the trajectory sample then mean the
  // same on every bus kind and port, whatever collection deadline the bus needs (node_config.hpp).
  in_.now = cycle_start_ + cfg_.step_time_offset;
  in_.drives_configured = master_.operational();
  in_.command = control::HostCommand<Real>{};
  bool estop = false;
  if (!reset_pending_ || host_.emergency_stop_pending()) {
    if (!host_.take_command(in_.command, estop)) in_.command = control::HostCommand<Real>{};
  }
  if (in_.command.type == control::CommandType::kReset && !estop &&
      binding_.reset_faulted(master_, now)) {
    reset_pending_ = true;  // the drives first (see the header)
    reset_command_ = in_.command;
    reset_since_ = now;
    in_.command = control::HostCommand<Real>{};
  } else if (reset_pending_ && in_.command.type == control::CommandType::kNone &&
             (!DriveBinding::any_faulted(master_) ||
              now - reset_since_ > cfg_.reset_drive_timeout)) {
    reset_pending_ = false;
    in_.command = reset_command_;
  }
  if (estop && reset_pending_) {  // the e-stop wins: the waiting reset is dropped, and says so
    reset_pending_ = false;
    host_.reply(tag_can_id(reset_command_.id), tag_seq(reset_command_.id),
                host::RefusalReason::kBusy);
  }
  if (params_.motion_locked() && in_.command.type == control::CommandType::kEnable) {
    ++host_.counters().refused;  // a refused stored record: nothing may move (param_service.hpp)
    host_.reply(tag_can_id(in_.command.id), tag_seq(in_.command.id),
                host::RefusalReason::kParametersRefused);
    in_.command = control::HostCommand<Real>{};
  }
  if (master_.remapping() && (in_.command.type == control::CommandType::kEnable ||
                              in_.command.type == control::CommandType::kHome)) {
    ++host_.counters().refused;  // the torque probe's remap has a drive out of the cycle
    host_.reply(tag_can_id(in_.command.id), tag_seq(in_.command.id), host::RefusalReason::kBusy);
    in_.command = control::HostCommand<Real>{};
  }
  in_.emergency_stop = estop;
  in_.shutdown =
      shutdown_ != ShutdownState::kRunning;  // the core leaves enabled / moving for ready
  // The drives' feedback, taken once, after a fault reset has cleared the EMCYs the core has seen.
  if (in_.command.type == control::CommandType::kReset &&
      controller_.mode() == control::Mode::kFault)
    binding_.clear_seen_emcy();
  binding_.feedback(master_, in_.axis);
  const JogSetpoint jog = host_.take_jog();
  in_.jog.setpoint = jog.rates;
  in_.jog.keepalive = jog.fresh;
  in_.overrun = last_missed_;
  in_.timing = last_timing_;
  homing_inputs();
}

// Telemetry to the host, part one: the replies to what the step decided.
void ControllerNode::answer_host(hal::Nanos now, control::FaultCode fault) noexcept {
  if (out_.reply.valid) {
    host_.reply(out_.reply, fault);
    if (out_.reply.accepted && out_.reply.command == control::CommandType::kJog) {
      jog_running_ = true;
      motion_running_ = true;
      motion_start_ = now;
    }
  }
  if (out_.motion_reply.valid) {
    host_.reply(out_.motion_reply, fault);
    if (out_.motion_reply.accepted) {
      motion_running_ = true;
      motion_start_ = now;
    }
  }
  const bool jog_was_running = jog_running_;
  if (out_.mode != control::Mode::kMoving) jog_running_ = motion_running_ = false;
  if (jog_was_running && !jog_running_ &&
      (out_.mode == control::Mode::kFault || out_.mode == control::Mode::kReady))
    host_.jog_guard().stopped_by_controller();  // that stream must not start the joint again
  if (out_.new_fault) host_.report_new_fault();
}

// Outputs: the drive requests and torques to the master, and its RPDOs.
void ControllerNode::send_targets(hal::Nanos now) noexcept {
  // Targets: the controller's motor-shaft torques, the unit the master's edge converts to per
  // mille of the rated torque (units.hpp).
  std::array<canopen::Real, 3> tau{};
  for (std::size_t i = 0; i < 3 && i < master_.drive_count() && !homing_.driving(); ++i) {
    const bool stopping = shutdown_ != ShutdownState::kRunning;
    binding_.apply(master_, i, stopping ? control::DriveRequest::kDisable : out_.drive[i], now);
    tau[i] = stopping ? canopen::Real(0) : static_cast<canopen::Real>(out_.torque[i]);
  }
  master_.set_targets(tau);
  master_.end_cycle(now);
}

// Timing of this cycle, reported to the controller in the next one.
void ControllerNode::record_timing(hal::Nanos t_collected, hal::Nanos t_stepped, hal::Nanos t_sent,
                                   hal::Nanos t_end) noexcept {
  const bool missed = (t_end - t_begin_) > cfg_.deadline_budget || missed_ticks_ > 0;
  if (missed) ++counters_.deadline_misses;
  counters_.missed_ticks += missed_ticks_;
  last_timing_.period_ns = have_start_ ? cycle_start_ - prev_start_ : 0;
  last_timing_.stage_ns[static_cast<std::size_t>(control::TimingStage::kReceive)] =
      t_collected - t_begin_;
  last_timing_.stage_ns[static_cast<std::size_t>(control::TimingStage::kControl)] =
      t_stepped - t_collected;
  last_timing_.stage_ns[static_cast<std::size_t>(control::TimingStage::kTransmit)] =
      t_sent - t_stepped;
  last_timing_.stage_ns[static_cast<std::size_t>(control::TimingStage::kHost)] = t_end - t_sent;
  last_timing_.deadline_missed = missed;
  last_missed_ = missed;
  have_start_ = true;
  if (capture_.recording())  // the drives' torques are read only while a capture records
    capture_.record(out_.telemetry, missed, measured_torque(master_));  // capture_service.hpp
}

// The homing sequence's outcome for this cycle's step: done once (the master already converts with
// the new offsets), or its fault once.
void ControllerNode::homing_inputs() noexcept {
  // A drive that rebooted restarted its incremental counter wherever the shaft stood: the offset
  // homing found for it is gone (homing_sequence.hpp: persistence), and the machine must home
  // again.
  for (std::size_t i = 0; i < 3 && i < master_.drive_count(); ++i) {
    if (master_.feedback(i).reboots == reboots_seen_[i]) continue;
    reboots_seen_[i] = master_.feedback(i).reboots;
    if (!cfg_.offsets_known) offsets_known_ = false;
  }
  in_.offsets_known = offsets_known_;
  in_.homing_done = false;
  in_.homing_fault = control::FaultCode::kNone;
  if (controller_.mode() != control::Mode::kHoming) return;
  // Done is presented on a cycle with every axis's feedback fresh: the core restarts its rate
  // filters and the held pose from this cycle's theta, the first in the new offsets; an axis
  // whose TPDO missed it would keep its old, uncalibrated angle there and read the offset's jump
  // as motion (overspeed) and hold the wrong pose. The sequence stays done until then.
  bool all_fresh = true;
  for (const auto& a : in_.axis) all_fresh = all_fresh && a.fresh;
  if (homing_.done() && all_fresh) {
    offsets_known_ = true;
    in_.offsets_known = true;
    in_.homing_done = true;
  } else if (homing_.fault() != control::FaultCode::kNone &&
             (homing_.phase() == HomingSequence::Phase::kRestore ||
              homing_.phase() == HomingSequence::Phase::kFailed)) {
    in_.homing_fault = homing_.fault();
    in_.homing_fault_axis = homing_.fault_axis();
  }
}

// Starts the sequence when the core entered homing, runs it, and ends it when the core left.
void ControllerNode::homing_step(hal::Nanos now) noexcept {
  const bool homing_mode = out_.mode == control::Mode::kHoming;
  if (homing_mode && homing_last_mode_ != control::Mode::kHoming)
    homing_.start(cfg_.homing.for_method(host_.home_method()), now);
  if (!homing_mode && homing_.driving()) homing_.abort(now);
  homing_last_mode_ = out_.mode;
  const bool was_driving = homing_.driving();
  homing_.step(master_, now);
  if (was_driving && !homing_.driving()) binding_.forget();  // the core's requests apply again
}

void ControllerNode::host_stage(hal::Nanos now, const control::FaultRecord& first) noexcept {
  const control::FaultCode fault = first.code;
  hal::CanFrame f{};
  const control::Mode mode = controller_.mode();
  const bool still = mode == control::Mode::kBoot || mode == control::Mode::kConfiguring ||
                     mode == control::Mode::kReady || mode == control::Mode::kFault;
  host_.jog_guard().cycle(jog_gap_cycles_);
  while (tap_.host_frames().pop(f)) {
    if (!host_.admit(f, fault)) continue;  // refused and counted (host_frame_check.hpp)
    if (f.id == host::id::kParamData && !params_.upload_open()) host_.gate().count_stray_piece();
    if (ParamService::owns(f.id)) {
      params_.decode(f, still, fault, host_);
    } else if (CaptureService::owns(f.id)) {
      capture_.decode(f, host_, master_);
    } else {
      host_.decode(f, cfg_, jog_running_, fault);
    }
  }
  params_.step(fault, host_);  // a record commit's next words (param_commit.hpp)
  GainRequest g;
  while (host_.take_gain(g)) apply_gain(g, fault);
  host_.apply_table_ops(controller_, fault);  // table upload rows (host_server.hpp)
  host_.apply_step(controller_, fault);       // a step command (hold_step.hpp)

  fill_snapshot(now, first);
  const bool period_busy = forecast_.busy(cycle_start_, cycle_start_ + cfg_.period);
  // A record read-back or a capture fetch takes the host frame of a quiet period once the replies
  // are out.
  // While a torque probe runs, no host frame in the period after one (bus_load.hpp).
  const bool probe_rest =
      host_sent_last_ && master_.torque_probe() != canopen::CanopenMaster::kNoProbe;
  const bool sending = !probe_rest && ((!period_busy && !host_.replies_pending() &&
                                        (params_.next_frame(f) || capture_.next_frame(f))) ||
                                       host_.next_frame(snapshot_, f, period_busy));
  host_sent_last_ = sending;
  if (sending && tap_.send(f) != hal::SendStatus::kOk) {
    ++counters_.host_send_failures;
    ++host_.counters().send_failures;
  }
  (void)telemetry_.push(out_.telemetry);  // a full ring drops and counts (TelemetryRing)
}

// Gains change through Controller::configure, which the core refuses while it drives the motors
// (a gain step under load would be a torque step): the host disables first.
void ControllerNode::apply_gain(const GainRequest& g, control::FaultCode fault) noexcept {
  if (g.read)
    return host_.reply(host::id::kGain, g.seq, host::RefusalReason::kAccepted, gain_in_force(g));
  control::ControllerConfig<Real> c = controller_.config();
  for (std::size_t i = 0; i < 3; ++i) {
    if (g.axis != 255 && g.axis != i) continue;
    control::PidGains<Real>& p = c.gains[i];
    switch (g.gain) {
      case host::Gain::kKp:
        p.kp = g.value;
        break;
      case host::Gain::kKi:
        p.ki = g.value;
        break;
      case host::Gain::kKd:
        p.kd = g.value;
        break;
      case host::Gain::kDerivativeCutoff:
        p.derivative_cutoff_hz = g.value;
        break;
      case host::Gain::kFeedforward:
        c.feedforward = g.value != Real(0);
        break;
    }
  }
  if (controller_.configure(c)) {
    ++counters_.gain_changes;
    host_.reply(host::id::kGain, g.seq, host::RefusalReason::kAccepted);
  } else {
    ++host_.counters().refused;
    host_.reply(host::id::kGain, g.seq, host::RefusalReason::kWrongMode,
                std::uint32_t{static_cast<std::uint8_t>(control::Refusal::kBusy)} |
                    std::uint32_t{static_cast<std::uint8_t>(fault)} << 8);
  }
}

// A gain read's answer: the value's float32 bits (host_protocol.hpp kGainRead), in force or a bound
// of the range the host server checks (GainLimits).
std::uint32_t ControllerNode::gain_in_force(const GainRequest& g) const noexcept {
  const control::ControllerConfig<Real>& c = controller_.config();
  const std::size_t i = g.axis < 3 ? g.axis : 0;
  const control::PidGains<Real>& p = c.gains[i];
  const GainLimits& lim = cfg_.gain_limits;
  const bool low = g.read_of == host::GainReadOf::kLowerBound,
             in_force = g.read_of == host::GainReadOf::kInForce;
  Real v = 0;
  switch (g.gain) {
    case host::Gain::kKp:
      v = in_force ? p.kp : (low ? lim.kp_min[i] : lim.kp_max[i]);
      break;
    case host::Gain::kKi:
      v = in_force ? p.ki : (low ? Real(0) : lim.ki_max[i]);
      break;
    case host::Gain::kKd:
      v = in_force ? p.kd : (low ? Real(0) : lim.kd_max[i]);
      break;
    case host::Gain::kDerivativeCutoff:
      v = in_force ? p.derivative_cutoff_hz : (low ? lim.cutoff_min_hz : lim.cutoff_max_hz);
      break;
    case host::Gain::kFeedforward:
      v = in_force ? (c.feedforward ? Real(1) : Real(0)) : (low ? Real(0) : Real(1));
      break;
  }
  return std::bit_cast<std::uint32_t>(static_cast<float>(v));
}

void ControllerNode::fill_snapshot(hal::Nanos now, const control::FaultRecord& first) noexcept {
  const auto& t = out_.telemetry;
  StatusSnapshot& s = snapshot_;
  s.mode = out_.mode;
  s.fault_count = out_.fault_count;
  s.first_fault = first.code;
  s.fault_axis = first.axis;
  s.drive_flags = 0;
  for (std::size_t i = 0; i < 3 && i < master_.drive_count(); ++i) {
    const control::DriveStatus d = drive_status(master_.feedback(i));
    if (d == control::DriveStatus::kEnabled) s.drive_flags |= static_cast<std::uint8_t>(1u << i);
    if (d == control::DriveStatus::kFault)
      s.drive_flags |= static_cast<std::uint8_t>(1u << (i + 3));
    // What is true of the drive: its statusword's state, and whether it is still heard at all.
    s.drive_state[i] = static_cast<std::uint8_t>(
        static_cast<std::uint32_t>(d) |
        (master_.feedback(i).heartbeat_lost ? host::kDriveHeartbeatLost : 0u));
  }
  const auto& rec = out_.recovery;
  s.recovery = rec.active ? rec.cause : control::FaultCode::kNone;
  s.singularity = static_cast<std::uint8_t>(rec.nearest());
  s.singularity_margin = rec.margin();
  s.unpowered_motion = out_.unpowered_motion;
  s.planning = controller_.planning();
  s.cycle = t.cycle;
  s.q = out_.q_estimate;
  s.q_desired = t.q_desired;  // the tracking error from it when a frame carries it
  s.theta = t.theta;
  s.torque = out_.torque;
  s.progress = motion_running_ ? control::seconds<Real>(now - motion_start_) : Real(0);
  const auto& ctl = controller_.timing().stage(control::TimingStage::kControl);
  s.compute_mean = control::seconds<Real>(ctl.mean());
  s.compute_max = control::seconds<Real>(ctl.max());
  s.jitter_p99 = control::seconds<Real>(controller_.timing().jitter().p99());
  s.deadline_misses = static_cast<std::uint32_t>(controller_.timing().deadline_misses());
  s.homing = homing_status(homing_, now);
}

void ControllerNode::request_shutdown(hal::Nanos) noexcept {
  if (shutdown_ != ShutdownState::kRunning) return;
  shutdown_ = ShutdownState::kDisabling;
  shutdown_cycles_ = 0;
}

void ControllerNode::shutdown_step() noexcept {
  ++shutdown_cycles_;
  bool off = true;
  for (std::size_t i = 0; i < master_.drive_count(); ++i)
    off = off && power_stage_off(master_.feedback(i));
  if (!off && shutdown_cycles_ < cfg_.shutdown_cycles && master_.operational()) return;
  shutdown_confirmed_ = off;
  // Every node, including any that never finished start-up: no PDOs, no motion from here on.
  (void)tap_.send(canopen::nmt_frame(canopen::NmtCommand::kEnterPreOperational, 0));
  shutdown_ = ShutdownState::kDone;
}

}  // namespace hip::app
