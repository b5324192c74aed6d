// sim/runner/lockstep_runner.cpp: see lockstep_runner.hpp.
#include "sim/runner/lockstep_runner.hpp"

#include <fmt/format.h>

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
constexpr double kRadToDeg = 57.295779513082320876798154814105;
}  // namespace

LockstepRunner::LockstepRunner(const LockstepOptions& options) : opt_(options) {
  if (opt_.substeps < 1 || opt_.period <= 0 || opt_.period % opt_.substeps != 0)
    throw std::invalid_argument("lockstep: the period must split into whole sub-steps");

  // The seed's choices: power-up instants (0..20 ms) and encoder index offsets (one turn).
  LockstepHarnessOptions ho;
  std::mt19937_64 rng(opt_.seed);
  for (std::size_t i = 0; i < 3; ++i) {
    ho.power_on_at[i] = static_cast<hal::Nanos>(rng() % 200) * 100'000;
    opt_.plant.encoder_index_offset[i] = static_cast<std::int32_t>(
        rng() % static_cast<std::uint64_t>(opt_.plant_parameters.encoder.counts_per_turn));
  }
  ho.period = opt_.period;
  ho.step = opt_.period / opt_.substeps;
  ho.collect_offset = opt_.collect_offset;
  ho.bus.bitrate = opt_.bitrate;
  ho.bus.rx_queue_frames = 512;
  ho.bus.tx_queue_frames = 64;
  ho.bus_name = "virtual:lockstep";
  ho.arbitration = true;
  // The drives' own position and velocity loops run in homing and in their stops and holds (CST
  // passes the torque through to the current loop): tuned on the load, as one tunes a real EPOS4
  // (load_tuned_gains.hpp); an uncalibrated machine gets the homing tuning.
  ho.drive_config = opt_.offsets_unknown ? homing_drive_configs(opt_.plant_parameters, opt_.q0)
                                         : load_tuned_drive_configs(opt_.plant_parameters, opt_.q0);
  plant_ = std::make_unique<Plant>(opt_.plant_parameters, opt_.plant);
  plant_->reset(opt_.q0);
  mechanism_ =
      std::make_unique<PlantMechanism>(*plant_, opt_.hold_until_enabled, opt_.measure_plant_cpu);
  harness_ = std::make_unique<LockstepHarness>(ho, *mechanism_);
  harness_->bus().set_fault_injector(&faults_);
  harness_->attach(*this);
  stage_ns_.reserve(kStepTimeSamples);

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
  override_ = std::make_unique<TorqueOverrideBus>(harness_->firmware_bus(), nc.master);
  node_ = std::make_unique<app::ControllerNode>(*override_, harness_->clock(), nc);
  override_->attach(node_->master());
  host_ = std::make_unique<LockstepHost>(*node_);
  node_->start(0);
  config_deadline_ = opt_.config_timeout;
}

hal::CanBus& LockstepRunner::add_foreign_node() {
  hal::CanBus& node = harness_->add_node();
  node.set_filters(
      std::array<hal::CanFilter, 1>{hal::CanFilter{0x7FF, 0x7FF}});  // receives nothing it keeps
  return node;
}

void LockstepRunner::restart_firmware() {
  host_.reset();
  node_.reset();
  hal::CanFrame f;
  while (harness_->firmware_bus().receive(f, now()).status == hal::RecvStatus::kFrame) {
  }
  override_ = std::make_unique<TorqueOverrideBus>(harness_->firmware_bus(), node_config_.master);
  node_ = std::make_unique<app::ControllerNode>(*override_, harness_->clock(), node_config_);
  override_->attach(node_->master());
  host_ = std::make_unique<LockstepHost>(*node_);
  node_->start(now());
  ever_operational_ = false;
  config_deadline_ = now() + opt_.config_timeout;
}

LockstepRunner::~LockstepRunner() = default;

void LockstepRunner::cycle() {
  const std::uint64_t k = harness_->cycles();
  const hal::Nanos t0 = static_cast<hal::Nanos>(k) * opt_.period;
  const Eigen::Vector3d taum = plant_->motor_torques();
  const Eigen::Vector3d cur = plant_->motor_currents();
  mechanism_->forget_sync();
  moving_[k % moving_.size()] = false;
  if (stall_left_ > 0) {  // the firmware does not run this period (stall_firmware)
    --stall_left_;
    ++stalled_;
    harness_->cycle(false);
    tpdo_silent_.fill(0);  // no SYNC went out: the drives' silence is not theirs
    harness_->clock().set(static_cast<hal::Nanos>(k + 1) * opt_.period);
    watchdog();
    return;
  }
  harness_->cycle();
  if (node_->master().operational()) ever_operational_ = true;
  moving_[k % moving_.size()] = node_->controller().mode() == control::Mode::kMoving;
  // No SYNC this cycle (the node not yet started): the pose now.
  const Eigen::Vector3d q = mechanism_->synced() ? mechanism_->q_at_sync() : plant_->q();
  const Eigen::Vector3d theta =
      mechanism_->synced() ? mechanism_->theta_at_sync() : plant_->theta();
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
      r.statusword[i] = harness_->drive(i).statusword();
    }
    const Eigen::Vector3d qd(r.qd[0], r.qd[1], r.qd[2]);
    r.err_deg = orientation_error(qd, q) * kRadToDeg;
    telemetry_.add(r);
    if (opt_.on_telemetry_row) opt_.on_telemetry_row(r, t0);
  }
  harness_->clock().set(static_cast<hal::Nanos>(k + 1) * opt_.period);
  if (on_cycle) on_cycle(*this);
  watchdog();
}

void LockstepRunner::begin_cycle(hal::Nanos t0) {
  node_->begin_cycle(t0, host_->missed_ticks() + stalled_);
  stalled_ = 0;
}

void LockstepRunner::finish_cycle(hal::Nanos now) {
  host_->before_finish();
  const auto w0 = std::chrono::steady_clock::now();
  node_->finish_cycle(now, now);
  if (stage_ns_.size() < stage_ns_.capacity())
    stage_ns_.push_back(
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - w0)
            .count());
  host_->after_finish();
}

void LockstepRunner::on_medium(const hal::CanFrame& f, hal::Nanos now) {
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

const std::vector<std::string>& LockstepRunner::bus_log() const {
  bus_log_.reserve(bus_frames_.size());
  for (std::size_t i = bus_log_.size(); i < bus_frames_.size(); ++i)
    bus_log_.push_back(
        hal::format_candump_log(bus_frames_[i], kBusLogEpoch + bus_frames_[i].timestamp, "vcan0"));
  return bus_log_;
}

void LockstepRunner::watchdog() {
  const auto& m = node_->master();
  const double t = static_cast<double>(now()) * 1e-9;
  if (m.phase() == canopen::MasterPhase::kFailed) {
    const auto& e = m.error();
    throw LockstepStall(
        fmt::format("lockstep watchdog: the firmware node's master failed at t = {:.3f} s: {} "
                    "(drive {}, node {})",
                    t, e.name(), e.drive + 1, e.node));
  }
  if (!m.operational() && !ever_operational_ && now() > config_deadline_) {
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
          i + 1, i + 1, tpdo_silent_[i], t, harness_->drive(i).statusword(),
          static_cast<unsigned>(harness_->drive(i).nmt_state())));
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
  throw LockstepStall(
      fmt::format("lockstep watchdog: {} did not happen within {} cycles (t = {:.3f} s, "
                  "controller mode {}, {} faults latched{}{})",
                  what, max_cycles, static_cast<double>(now()) * 1e-9, control::mode_name(c.mode()),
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
