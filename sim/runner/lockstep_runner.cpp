// sim/runner/lockstep_runner.cpp: see lockstep_runner.hpp.
#include "sim/runner/lockstep_runner.hpp"

#include <fmt/format.h>
#include <time.h>

#include <chrono>
#include <cmath>
#include <random>

#include "firmware/canopen/cia301.hpp"
#include "firmware/model/dynamics.hpp"
#include "firmware/model/kinematics.hpp"
#include "hal/can_bit_time.hpp"
#include "hal/can_text.hpp"
#include "sim/runner/load_tuned_gains.hpp"

namespace hip::sim::runner {

// Velocity loop at kHomingVelocityBandwidth on each axis's own inertia at q0 (motor side, with the
// rotor), PI zero a quarter of it, position loop a quarter of the velocity loop.
std::array<epos::DriveConfig, 3> homing_drive_configs(const model::Parameters<double>& p,
                                                      const Eigen::Vector3d& q0) {
  constexpr double kHomingVelocityBandwidth = 60.0;  // rad/s
  const std::array<double, 3> j_motor = motor_side_inertias(p, q0);
  std::array<epos::DriveConfig, 3> c{};
  for (std::size_t i = 0; i < 3; ++i) {
    c[i].gains.velocity_kp = kHomingVelocityBandwidth * j_motor[i] / p.motor.torque_constant;
    c[i].gains.velocity_ki = c[i].gains.velocity_kp * kHomingVelocityBandwidth / 4.0;
    c[i].gains.position_kp = kHomingVelocityBandwidth / 4.0;
  }
  return c;
}

namespace {
double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
constexpr double kRadToDeg = 57.295779513082320876798154814105;
}  // namespace

LockstepRunner::LockstepRunner(const LockstepOptions& options) : opt_(options) {
  if (opt_.substeps < 1 || opt_.period <= 0 || opt_.period % opt_.substeps != 0)
    throw std::invalid_argument("lockstep: the period must split into whole sub-steps");
  const hal::Nanos dt = opt_.period / opt_.substeps;
  if (opt_.collect_offset <= 0 || opt_.collect_offset >= opt_.period ||
      opt_.collect_offset % dt != 0)
    throw std::invalid_argument(
        "lockstep: the collect offset must be a sub-step inside the period");

  // The seed's choices: power-up instants (0..20 ms) and encoder index offsets (one turn).
  std::mt19937_64 rng(opt_.seed);
  for (std::size_t i = 0; i < 3; ++i) {
    power_on_[i] = static_cast<hal::Nanos>(rng() % 200) * 100'000;
    opt_.plant.encoder_index_offset[i] = static_cast<std::int32_t>(
        rng() % static_cast<std::uint64_t>(opt_.plant_parameters.encoder.counts_per_turn));
  }

  hal::VirtualBusConfig bc;
  bc.bitrate = opt_.bitrate;
  bc.rx_queue_frames = 512;
  bc.tx_queue_frames = 64;
  bus_ = std::make_unique<hal::VirtualBus>(clock_, bc, "virtual:lockstep");
  bus_->set_fault_injector(&faults_);
  node_ep_ = bus_->open_endpoint();
  for (auto& ep : drive_ep_) ep = bus_->open_endpoint();
  tap_ = bus_->open_endpoint();
  arbiter_ = std::make_unique<bus::Arbiter>(*bus_, clock_);
  node_port_ = std::make_unique<bus::ArbitratedPort>(*node_ep_);
  arbiter_->add(*node_port_);
  for (std::size_t i = 0; i < 3; ++i) {
    drive_port_[i] = std::make_unique<bus::ArbitratedPort>(*drive_ep_[i]);
    arbiter_->add(*drive_port_[i]);
  }

  // The drives' own position and velocity loops run in homing and in their stops and holds (CST
  // passes the torque through to the current loop): tuned on the load, as one tunes a real EPOS4
  // (load_tuned_gains.hpp); an uncalibrated machine gets the homing tuning.
  std::array<epos::DriveConfig, 3> drive_config =
      load_tuned_drive_configs(opt_.plant_parameters, opt_.q0);
  if (opt_.offsets_unknown) drive_config = homing_drive_configs(opt_.plant_parameters, opt_.q0);
  for (std::size_t i = 0; i < 3; ++i) {
    sinks_.push_back(std::make_unique<epos::BusSink>(*drive_port_[i]));
    drives_.push_back(std::make_unique<epos::Epos4Drive>(static_cast<canopen::NodeId>(i + 1),
                                                         *sinks_[i], drive_config[i]));
  }
  stage_ns_.reserve(kStepTimeSamples);
  plant_ = std::make_unique<Plant>(opt_.plant_parameters, opt_.plant);
  plant_->reset(opt_.q0);

  // The node's configuration from the controller's parameter set (app::make_node_config: the
  // master's encoder, gear and current limit follow the same parameters as the core), with this
  // run's controller configuration, timing and the calibrated encoder index offsets.
  app::NodeConfig nc = app::make_node_config(opt_.controller.parameters);
  nc.controller = opt_.controller;
  nc.period = opt_.period;
  nc.collect_offset = opt_.collect_offset;
  nc.deadline_budget = opt_.period;
  nc.bitrate = opt_.bitrate;
  if (opt_.offsets_unknown) {  // homing finds them (homing_run.hpp)
    nc.offsets_known = false;
    const auto& pp = opt_.controller.parameters;
    nc.homing = app::make_homing_plans(
        opt_.homing, pp.encoder.counts_per_turn,
        {static_cast<double>(pp.drive[0].gear_ratio), static_cast<double>(pp.drive[1].gear_ratio),
         static_cast<double>(pp.drive[2].gear_ratio)});
  } else {
    for (std::size_t i = 0; i < 3; ++i)
      nc.master.drives[i].units.zero_offset = opt_.plant.encoder_index_offset[i];
  }
  node_config_ = nc;
  override_ = std::make_unique<TorqueOverrideBus>(*node_port_, nc.master);
  node_ = std::make_unique<app::ControllerNode>(*override_, clock_, nc);
  override_->attach(node_->master());
  host_ = std::make_unique<LockstepHost>(*node_);
  node_->start(0);
  config_deadline_ = opt_.config_timeout;
}

hal::CanBus& LockstepRunner::add_foreign_node() {
  hal::VirtualEndpoint* ep = bus_->open_endpoint();
  if (ep == nullptr)
    throw std::runtime_error("lockstep: no endpoint left on the virtual bus for another node");
  ep->set_filters(
      std::array<hal::CanFilter, 1>{hal::CanFilter{0x7FF, 0x7FF}});  // receives nothing it keeps
  foreign_ports_.push_back(std::make_unique<bus::ArbitratedPort>(*ep));
  arbiter_->add(*foreign_ports_.back());
  return *foreign_ports_.back();
}

void LockstepRunner::restart_firmware() {
  host_.reset();
  node_.reset();
  hal::CanFrame f;
  while (node_port_->receive(f, clock_.now()).status == hal::RecvStatus::kFrame) {
  }
  override_ = std::make_unique<TorqueOverrideBus>(*node_port_, node_config_.master);
  node_ = std::make_unique<app::ControllerNode>(*override_, clock_, node_config_);
  override_->attach(node_->master());
  host_ = std::make_unique<LockstepHost>(*node_);
  node_->start(clock_.now());
  ever_operational_ = false;
  config_deadline_ = clock_.now() + opt_.config_timeout;
}

LockstepRunner::~LockstepRunner() = default;

void LockstepRunner::cycle() {
  const hal::Nanos t0 = static_cast<hal::Nanos>(k_) * opt_.period;
  const hal::Nanos dt = opt_.period / opt_.substeps;
  clock_.set(t0);
  const Eigen::Vector3d taum = plant_->motor_torques();
  const Eigen::Vector3d cur = plant_->motor_currents();
  have_sync_state_ = false;
  moving_[k_ % moving_.size()] = false;
  if (stall_left_ > 0) {  // the firmware does not run this period (stall_firmware)
    --stall_left_;
    ++stalled_;
    for (int s = 0; s < opt_.substeps; ++s) substep(t0 + s * dt, dt, false);
    tpdo_silent_.fill(0);  // no SYNC went out: the drives' silence is not theirs
    ++k_;
    clock_.set(static_cast<hal::Nanos>(k_) * opt_.period);
    watchdog();
    return;
  }
  node_->begin_cycle(t0, host_->missed_ticks() + stalled_);
  stalled_ = 0;
  for (int s = 0; s < opt_.substeps; ++s) {
    const hal::Nanos now = t0 + s * dt;
    substep(now, dt, now - t0 == opt_.collect_offset);
  }
  if (node_->master().operational()) ever_operational_ = true;
  moving_[k_ % moving_.size()] = node_->controller().mode() == control::Mode::kMoving;
  if (!have_sync_state_) {  // no SYNC this cycle (the node not yet started): the pose now
    q_sync_ = plant_->q();
    theta_sync_ = plant_->theta();
  }
  const Eigen::Vector3d& q = q_sync_;
  const Eigen::Vector3d& theta = theta_sync_;
  if (opt_.record_telemetry) {
    const auto& out = node_->output();
    const auto& tm = out.telemetry;
    TelemetryRow r;
    r.t = static_cast<double>(t0) * 1e-9;
    r.mode = static_cast<int>(out.mode);
    r.phase = static_cast<int>(tm.phase);
    for (std::size_t i = 0; i < 3; ++i) {
      const int a = static_cast<int>(i);
      r.qd[i] = tm.q_desired[i];
      r.q[i] = q(a);
      r.qe[i] = tm.q_estimate[i];
      r.theta[i] = theta(a);
      r.thetad[i] = tm.theta_desired[i];
      r.tau[i] = tm.torque[i];
      r.tauff[i] = tm.torque_feedforward[i];
      r.taum[i] = taum(a);
      r.current[i] = cur(a);
      r.statusword[i] = drives_[i]->statusword();
    }
    const Eigen::Vector3d qd(r.qd[0], r.qd[1], r.qd[2]);
    r.err_deg = orientation_error(qd, q) * kRadToDeg;
    telemetry_.add(r);
    if (opt_.on_telemetry_row) opt_.on_telemetry_row(r, t0);
  }
  ++k_;
  clock_.set(static_cast<hal::Nanos>(k_) * opt_.period);
  if (on_cycle) on_cycle(*this);
  watchdog();
}

void LockstepRunner::substep(hal::Nanos now, hal::Nanos dt, bool collect) {
  clock_.set(now);
  if (collect) {
    host_->before_finish();
    const auto w0 = std::chrono::steady_clock::now();
    node_->finish_cycle(now, now);
    if (stage_ns_.size() < stage_ns_.capacity())
      stage_ns_.push_back(std::chrono::duration_cast<std::chrono::nanoseconds>(
                              std::chrono::steady_clock::now() - w0)
                              .count());
    host_->after_finish();
  }
  for (std::size_t i = 0; i < 3; ++i) {
    if (!powered_[i] && now >= power_on_[i]) {
      drives_[i]->power_on(now);
      powered_[i] = true;
    }
  }
  hal::CanFrame f;
  sync_this_substep_ = false;
  for (std::size_t i = 0; i < 3; ++i) {
    while (drive_ep_[i]->receive(f, now).status == hal::RecvStatus::kFrame) {
      if (f.id == canopen::cob::kSync && !f.rtr) on_sync_arrival();
      if (powered_[i]) drives_[i]->on_frame(f, now);
    }
  }
  while (tap_->receive(f, now).status == hal::RecvStatus::kFrame) {
    count_on_medium(f);
    for (std::size_t i = 0; i < 3; ++i) {
      if (!f.rtr && f.id == canopen::cob::kTpdo1 + (i + 1)) {
        ++tpdo_seen_[i];
        tpdo_silent_[i] = -1;  // reset at the end of this cycle
      }
    }
    if (opt_.record_bus) {
      bus_frames_.push_back(f);
      if (opt_.on_bus_line)
        opt_.on_bus_line(hal::format_candump_log(f, kBusLogEpoch + f.timestamp, "vcan0"), now);
    }
  }
  std::array<MotorCommand, 3> cmd{};
  for (std::size_t i = 0; i < 3; ++i) {
    const MotorFeedback fb = plant_->feedback(static_cast<int>(i));
    if (powered_[i]) cmd[i] = drives_[i]->step(now, dt, fb);
    // The holding brake (if the plant has one) follows the drive's brake output; unpowered,
    // engaged.
    plant_->set_brake_output(static_cast<int>(i), !powered_[i] || drives_[i]->brake_engaged());
  }
  arbiter_->run(now, now + dt);
  clock_.set(now);
  if (!released_) {
    released_ = !opt_.hold_until_enabled;
    if (!released_) {
      bool all = true;
      for (const auto& d : drives_)
        all = all && d->state() == canopen::cia402::State::kOperationEnabled;
      released_ = all;
    }
    if (!released_) return;  // still on the home lock: the mechanism does not move
  }
  try {
    if (opt_.measure_plant_cpu) {
      const double c0 = thread_cpu_s();
      plant_->step(static_cast<double>(dt) * 1e-9, cmd);
      plant_cpu_s_ += thread_cpu_s() - c0;
    } else {
      plant_->step(static_cast<double>(dt) * 1e-9, cmd);
    }
  } catch (const std::exception& e) {
    throw LockstepStall(fmt::format("lockstep watchdog: the plant did not step at t = {:.4f} s: {}",
                                    static_cast<double>(now) * 1e-9, e.what()));
  }
}

// Frames reach the tap in arrival order, so a period's count is complete when the first frame of
// a later period arrives (by then the cycle() of that period has recorded whether it was moving).
void LockstepRunner::count_on_medium(const hal::CanFrame& f) {
  const auto w = static_cast<std::uint64_t>(f.timestamp / opt_.period);
  if (w != window_) {
    if (moving_[window_ % moving_.size()] && w > window_) {
      const double period_bits =
          static_cast<double>(opt_.bitrate) * static_cast<double>(opt_.period) * 1e-9;
      worst_load_ = std::max(worst_load_, static_cast<double>(window_bits_) / period_bits);
    }
    window_ = w;
    window_bits_ = 0;
  }
  window_bits_ += hal::can_frame_bits(f);
}

// Once per sub-step that delivers a SYNC (every drive receives it in the same sub-step).
void LockstepRunner::on_sync_arrival() {
  if (sync_this_substep_) return;
  sync_this_substep_ = true;
  if (released_) plant_->close_interval();
  for (std::size_t i = 0; i < 3; ++i)
    if (powered_[i]) drives_[i]->sense(plant_->feedback(static_cast<int>(i)));
  if (!have_sync_state_) {
    q_sync_ = plant_->q();
    theta_sync_ = plant_->theta();
    have_sync_state_ = true;
  }
}

const std::vector<std::string>& LockstepRunner::bus_log() const {
  bus_log_.reserve(bus_frames_.size());
  for (std::size_t i = bus_log_.size(); i < bus_frames_.size(); ++i)
    bus_log_.push_back(
        hal::format_candump_log(bus_frames_[i], kBusLogEpoch + bus_frames_[i].timestamp, "vcan0"));
  return bus_log_;
}

void LockstepRunner::watchdog() {
  const auto& m = node_->master();
  const double t = static_cast<double>(clock_.now()) * 1e-9;
  if (m.phase() == canopen::MasterPhase::kFailed) {
    const auto& e = m.error();
    throw LockstepStall(
        fmt::format("lockstep watchdog: the firmware node's master failed at t = {:.3f} s: {} "
                    "(drive {}, node {})",
                    t, e.name(), e.drive + 1, e.node));
  }
  if (!m.operational() && !ever_operational_ && clock_.now() > config_deadline_) {
    throw LockstepStall(fmt::format(
        "lockstep watchdog: the firmware node is stuck in configuration after {:.3f} s (master {})",
        t, canopen::master_phase_name(m.phase())));
  }
  for (std::size_t i = 0; i < 3; ++i) {
    if (tpdo_silent_[i] < 0 || !m.operational() || !m.feedback(i).started) {  // not asked for one
      tpdo_silent_[i] = 0;
      continue;
    }
    if (++tpdo_silent_[i] >= opt_.watchdog_tpdo_cycles && opt_.watchdog_tpdo_cycles > 0) {
      throw LockstepStall(fmt::format(
          "lockstep watchdog: drive {} (node {}) sent no TPDO for {} cycles (t = {:.3f} s, CiA 402 "
          "statusword 0x{:04X}, NMT state 0x{:02X})",
          i + 1, i + 1, tpdo_silent_[i], t, drives_[i]->statusword(),
          static_cast<unsigned>(drives_[i]->nmt_state())));
    }
  }
}

void LockstepRunner::run_until(const std::function<bool()>& done, int max_cycles,
                               const std::string& what) {
  for (int k = 0; k < max_cycles; ++k) {
    if (done()) return;
    cycle();
  }
  if (done()) return;
  const auto& c = node_->controller();
  throw LockstepStall(fmt::format(
      "lockstep watchdog: {} did not happen within {} cycles (t = {:.3f} s, "
      "controller mode {}, {} faults latched{}{})",
      what, max_cycles, static_cast<double>(clock_.now()) * 1e-9, control::mode_name(c.mode()),
      c.supervisor().count(), c.supervisor().count() ? ", first: " : "",
      c.supervisor().count() ? control::fault_name(c.supervisor().fault(0).code) : ""));
}

void LockstepRunner::home() {
  const int max_boot = static_cast<int>(opt_.config_timeout / opt_.period) + 1;
  run_until([&] { return node_->controller().mode() == control::Mode::kHomingRequired; }, max_boot,
            "the controller reaching 'homing_required' (drives configured, offsets unknown)");
  host_->command(control::CommandType::kHome);
  const int max_homing =
      static_cast<int>(4.0 * opt_.homing.axis_timeout * 1e9 / static_cast<double>(opt_.period));
  run_until(
      [&] {
        const control::Mode m = node_->controller().mode();
        return m == control::Mode::kEnabled || m == control::Mode::kFault;
      },
      max_homing, "the homing ending (enabled or fault)");
  if (node_->controller().mode() == control::Mode::kFault) {
    const auto& sup = node_->controller().supervisor();
    throw LockstepStall(std::string("homing ended in fault ") +
                        std::string(control::fault_name(sup.count() ? sup.fault(0).code
                                                                    : control::FaultCode::kNone)));
  }
}

void LockstepRunner::bring_up() {
  if (opt_.offsets_unknown) return home();
  const int max_boot = static_cast<int>(opt_.config_timeout / opt_.period) + 1;
  run_until([&] { return node_->controller().mode() == control::Mode::kReady; }, max_boot,
            "the controller reaching 'ready' (drives configured)");
  host_->command(control::CommandType::kEnable);
  run_until([&] { return node_->controller().mode() == control::Mode::kEnabled; }, 1000,
            "the controller reaching 'enabled' (all drives in operation enabled)");
}

}  // namespace hip::sim::runner
