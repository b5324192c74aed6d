// firmware/control/controller.hpp: the 1 kHz control step, a pure function of (state, inputs)
// -> (state, outputs) in SI units (docs/DESIGN.md section 2, step 4). No heap, no exceptions, no
// I/O, no clock: `now` and every measurement come in through ControllerInput.
//
// API (types in controller_io.hpp):
//   Controller<S, TableN> c(config);                 // S = float on the MCU, double on the host;
//                                                      // TableN rows of fixed table storage
//                                                      // (32 B per row in float)
//   c.step(const ControllerInput<S>&, ControllerOutput<S>&) noexcept;   // once per SYNC
//   c.load_table(text) -> TableLoadResult             // outside the cycle; refused while a table
//                                                      // motion runs (the player reads the table)
//   c.table_begin(), table_push(t, q), table_finish(), table_abort()   // the same, row by row
//   c.table_finish_start(), table_build(rows), table_building()   // the finish, spread over cycles
//   c.configure(config) -> bool                        // outside the cycle, only when not driving
//   c.step_hold_to(theta) -> Refusal                   // a step of the held pose (tuning)
//   c.mode(), c.supervisor(), c.timing(), c.config(), c.table()   // read-only views
// Binding (the application): per SYNC, fill ControllerInput from the master (theta per axis in
// joint-side rad with its fresh flag, the decoded DriveStatus, statusword, EMCY code, heartbeat
// state), the host protocol (one HostCommand, jog setpoint + keepalive, e-stop level) and the
// previous cycle's timing; call step(); send torque[i] as the drive's target torque (N*m at the
// motor shaft -> per mille of 6076 at the CANopen edge) and drive[i] to the master's CiA 402 state
// machine; push telemetry into a TelemetryRing; send reply / motion_reply and new faults to the
// host.
//
// The cycle, in order:
//   1. feedback: theta per axis (kept from the last fresh TPDO); the angle and rate the PID acts
//      on from the motion observer (motion_observer.hpp: the measurement plus the model's
//      acceleration, i.e. the previous cycle's thetaddot_d when the feedforward is on), and a
//      model-free rate by filtered differences for the supervisor (rate_filter.hpp explains why
//      not 606C);
//   2. q estimate: forward kinematics seeded with the previous q (model, eq. 6), margins a/b;
//   3. mode events and the host command (mode_machine.hpp admits, this file checks the motion);
//   4. desired state: hold / trajectory player / jog (trajectory_*.hpp);
//   5. inverse kinematics theta_d (eq. 1-6) and its rates thetadot_d, thetaddot_d (eq. 7-8 and
//      their derivative, model jacobian.hpp);
//   6. computed-torque feedforward: the motor torques of model::inverse_dynamics (the fused
//      evaluation that also gave step 5's IK and rates) at the desired state (link dynamics by
//      virtual work, equal to J^T (H qddot + C qdot + G), plus gear, rotor inertia, friction),
//      sampled feedforward_lead (1.5 periods) ahead: the torque computed at SYNC k acts from
//      SYNC k+1 for one period. The PID compares the desired state at the measurement's time;
//   7. PID per motor around it (pid.hpp) on the observer's angle and rate, clamped to the torque
//      limit min(torque_limit, I_max k_t);
//   8. supervisor (supervisor.hpp): faults latch, the most severe reaction overrides 1-7;
//   9. outputs and telemetry.
// step() calls one member function per stage, in this order: begin_step (the step's time, the
// restart after homing), feedback, estimate, handle_commands, desired_motion_stage (4 and 5),
// feedforward, pid, supervise, outputs, fill_telemetry; StepState carries what they hand on.
// Fault reactions (fault_codes.hpp has the policy): a hold keeps the drives enabled and holds the
// stopped pose with the gravity torque at the measured pose as feedforward (in motor space when
// the pose is lost). A reset brings powered drives straight back (resume), disabled ones on the
// next enable; either way the torque starts at the gravity value at the measured pose and the
// PID's gains ramp in over resume_ramp, and with a holding brake fitted the controller holds the
// gravity torque for the brake's release time before it moves. Recovery (recovery.hpp): enabled
// with no valid pose, it holds and jogs in motor space only, and returns to q-space control at
// the measured pose as soon as the pose is valid; the pose faults (kinematics_failure,
// singularity, workspace_limit) are checked only under q-space control.
// Replies: every command gets `reply` in the cycle it arrives (accepted or refused with a
// Refusal), except a planned motion (move, paper, table) that passes the mode check: its answer
// is `motion_reply`, when motion_planner.hpp has planned it and motion_validator.hpp has checked
// the whole motion (or a disable or a fault cancelled the work), both spread over cycles within
// ControllerConfig's per-cycle bound (plan_candidates_per_cycle, plan_checks_per_cycle); planning()
// is true meanwhile. Faults: `faults` holds the latched ones (code, axis, cycle,
// detail), `new_fault` marks the cycle one latched.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "firmware/control/controller_io.hpp"
#include "firmware/control/motion_observer.hpp"
#include "firmware/control/motion_planner.hpp"
#include "firmware/control/motion_validator.hpp"
#include "firmware/control/rate_filter.hpp"
#include "firmware/control/recovery.hpp"
#include "firmware/control/seconds.hpp"
#include "firmware/control/trajectory_player.hpp"
#include "firmware/control/workspace_check.hpp"
#include "firmware/model/dynamics.hpp"
#include "firmware/model/jacobian.hpp"
#include "firmware/model/kinematics.hpp"

namespace hip::control {

template <typename S, std::size_t TableN = 1024>
class Controller {
 public:
  using Config = ControllerConfig<S>;
  using Table = TableTrajectory<S, TableN>;
  using Player = TrajectoryPlayer<S, TableN>;
  using Validator = MotionValidator<S, TableN>;
  using Planner = MotionPlanner<S, TableN>;

  explicit Controller(const Config& cfg = Config{}) noexcept
      : cfg_(cfg), dyn_(model::make_dynamics_model(cfg_.parameters)) {
    sup_.configure(cfg_.supervisor);
    timing_ = CycleTiming(cfg_.period);
  }

  const Config& config() const noexcept { return cfg_; }
  Mode mode() const noexcept { return mode_; }
  const Supervisor<S>& supervisor() const noexcept { return sup_; }
  const CycleTiming& timing() const noexcept { return timing_; }
  const Table& table() const noexcept { return table_; }
  const TrajectorySample<S>& desired() const noexcept { return desired_; }
  MotionPhase phase() const noexcept { return phase_; }
  // A commanded motion is being planned or checked (the reply and the start follow).
  bool planning() const noexcept { return planner_.busy() || validator_.busy(); }

  // Replaces the configuration; refused (false) while the drives are being driven.
  bool configure(const Config& cfg) noexcept {
    if (driving_mode()) return false;
    cfg_ = cfg;
    dyn_ = model::make_dynamics_model(cfg_.parameters);
    sup_.configure(cfg_.supervisor);
    return true;
  }

  // A step of the held pose to the pose of motor angles `theta` (joint side), at once: the PID's
  // step response for tuning (sim/runner/step_response.hpp). Outside the cycle, only while enabled
  // and holding under q-space control with no motion being planned, to a pose inside the
  // workspace (hold_step.hpp builds the target).
  Refusal step_hold_to(const Vec3<S>& theta) noexcept {
    if (mode_ != Mode::kEnabled || source_ != Source::kHold || recovering_)
      return Refusal::kNotEnabled;
    if (planning()) return Refusal::kBusy;
    const auto fk = model::forward_kinematics(theta, desired_.q, cfg_.fk_max_iterations);
    if (fk.status != model::KinStatus::kOk) return Refusal::kInvalidArgument;
    if (!within_workspace(cfg_.workspace, fk.q)) return Refusal::kOutOfWorkspace;
    desired_ = TrajectorySample<S>{};
    desired_.q = fk.q;
    return Refusal::kNone;
  }

  TableLoadResult load_table(std::string_view text) noexcept {
    if (table_in_use()) return {TableStatus::kBusy, 0};
    table_open_ = false;
    return parse_table_text(text, table_);
  }

  // The same table, row by row (the host protocol's upload): table_begin() drops the loaded
  // table, table_push() appends one row (every row must lie inside the workspace), and
  // table_finish() validates and builds the spline; until it succeeds no table can be run.
  // table_abort() ends a broken upload. All refused (kBusy) while a table motion runs.
  TableLoadResult table_begin() noexcept {
    if (table_in_use()) return {TableStatus::kBusy, 0};
    table_.begin();
    table_open_ = true;
    return {};
  }
  TableLoadResult table_push(S t, const Vec3<S>& q) noexcept {
    const std::size_t row = table_.size() + 1;
    if (!table_open_) return {TableStatus::kBusy, row};
    if (!std::isfinite(t) || !q.allFinite()) return {TableStatus::kNotFinite, row};
    if (!within_workspace(cfg_.workspace, q)) return {TableStatus::kOutOfWorkspace, row};
    if (table_.size() >= TableN) return {TableStatus::kTooManyRows, row};
    table_.push(t, q);
    return {};
  }
  TableLoadResult table_finish() noexcept {
    if (!table_open_) return {TableStatus::kBusy, 0};
    table_open_ = false;
    return table_.finish();  // clears the table on failure
  }
  // The same build spread over cycles (the node's upload): table_finish_start() is O(1), then
  // table_build(rows) does at most `rows` units (trajectory_table.hpp) while table_building();
  // the call that ends the build returns the finish's result. No table runs until it ends kOk.
  TableLoadResult table_finish_start() noexcept {
    if (!table_open_) return {TableStatus::kBusy, 0};
    table_open_ = false;
    return table_.start_build();
  }
  bool table_building() const noexcept { return table_.building(); }
  TableLoadResult table_build(std::size_t rows) noexcept { return table_.build(rows); }
  void table_abort() noexcept {
    if (!table_open_) return;
    table_open_ = false;
    table_.clear();
  }

  void step(const ControllerInput<S>& in, ControllerOutput<S>& out) noexcept {
    StepState s;
    begin_step(in, out, s);
    feedback(in, s);
    estimate(s);
    handle_commands(in, out, s);
    desired_motion_stage(in, s);
    feedforward(s);
    pid(s);
    supervise(in, out, s);
    outputs(in, out, s);
    fill_telemetry(out, s.theta, s.thetadot);
  }

 private:
  // What the stages of one step() hand on to the later ones (step's locals, in one place).
  struct StepState {
    S dt = S(0);
    bool homed_now = false;
    bool all_have = true;
    bool kin_ok = true;
    bool in_workspace = false;  // q_est_ within the workspace (evaluated when all_have)
    Vec3<S> theta = Vec3<S>::Zero();
    Vec3<S> thetadot = Vec3<S>::Zero();
    bool estop = false;
    bool enable_timeout = false;
    bool keepalive_ok = false;
    Vec3<S> tau_f = Vec3<S>::Zero();
    bool traj_fail = false;
    bool resume_hold = false;
    bool fault_hold = false;
    Vec3<S> gravity = Vec3<S>::Zero();
    bool driving = false;
    S limit = S(0);
    std::array<bool, 3> saturated{};
  };

  // 0. The step's time and, after homing, the restart of the filters from the new theta.
  void begin_step(const ControllerInput<S>& in, ControllerOutput<S>& out, StepState& s) noexcept {
    // The time since the last step: the period, or more after skipped ticks (a stalled thread,
    // a late wake-up; the drives held their targets meanwhile). The observer, the rate filter,
    // the integral and the jog integrate the time that really passed: with the nominal period,
    // an n-period gap's motion would read as a rate n times too high and the PID would kick
    // (test_closed_loop's stalls). Clamped to [period / 4, kMaxStepGapPeriods periods].
    const S period = seconds<S>(cfg_.period);
    s.dt = cycle_ == 0
               ? period
               : std::clamp(seconds<S>(in.now - now_), period / S(4), period * kMaxStepGapPeriods);
    ++cycle_;
    now_ = in.now;
    out.reply = CommandReply{};
    out.motion_reply = CommandReply{};
    timing_.add(in.timing);

    // Homing done: theta's zero offsets changed this cycle, so the rate filters, observers and
    // the pose estimate restart from the new theta instead of reading the jump as motion.
    offsets_known_ = in.offsets_known;
    s.homed_now = mode_ == Mode::kHoming && in.homing_done;
    if (s.homed_now) {
      for (std::size_t i = 0; i < 3; ++i) {
        if (!in.axis[i].fresh) continue;
        rate_[i].reset(in.axis[i].theta);
        observer_[i].reset(in.axis[i].theta);
      }
      q_est_ = Vec3<S>::Zero();
    }
  }

  // 1. Feedback.
  void feedback(const ControllerInput<S>& in, StepState& s) noexcept {
    for (std::size_t i = 0; i < 3; ++i) {
      const AxisFeedback<S>& fb = in.axis[i];
      if (fb.fresh && std::isfinite(fb.theta)) {
        theta_[i] = fb.theta;
        have_[i] = true;
      }
      rate_[i].update(theta_[i], fb.fresh && have_[i], s.dt, cfg_.gains[i].derivative_cutoff_hz);
      // The acceleration that acted since the last cycle: the desired one when the feedforward
      // produces it (motion_observer.hpp); none for PID alone.
      const S u = cfg_.feedforward ? thetaddot_d_[static_cast<int>(i)] : S(0);
      observer_[i].update(theta_[i], fb.fresh && have_[i], u, s.dt,
                          cfg_.gains[i].derivative_cutoff_hz);
      s.all_have = s.all_have && have_[i];
    }
    s.theta = Vec3<S>(theta_[0], theta_[1], theta_[2]);
    s.thetadot = Vec3<S>(rate_[0].rate(), rate_[1].rate(), rate_[2].rate());
  }

  // 2. Pose estimate and singularity margins at the measured pose.
  void estimate(StepState& s) noexcept {
    bool kin_ok = true;
    if (s.all_have) {
      const auto fk =
          model::forward_kinematics(s.theta, q_est_, cfg_.fk_max_iterations, &q_est_trig_);
      fk_iterations_ = static_cast<std::uint8_t>(fk.iterations);
      kin_ok = fk.status == model::KinStatus::kOk;
      if (kin_ok) {
        q_est_ = fk.q;
        a_margin_ =
            fk.a_margin;  // jacobians(theta, q_est_)'s margins, from the FK's last evaluation
        b_margin_ = fk.b_margin;
      } else {
        const auto jac = model::jacobians(s.theta, q_est_);
        a_margin_ = jac.a_margin;
        b_margin_ = jac.b_margin;
      }
    }
    s.kin_ok = kin_ok;
    s.in_workspace = s.all_have && within_workspace(cfg_.workspace, q_est_);
    pose_cause_ = s.all_have ? recovery_cause(kin_ok, a_margin_, b_margin_,
                                              cfg_.plan_singularity_margin, s.in_workspace)
                             : FaultCode::kNone;
    kin_ok_ = s.all_have && kin_ok;
  }

  // 3. Mode events and the host command.
  void handle_commands(const ControllerInput<S>& in, ControllerOutput<S>& out,
                       StepState& s) noexcept {
    if (mode_ == Mode::kBoot) mode_ = Mode::kConfiguring;
    if (mode_ == Mode::kConfiguring && in.drives_configured && s.all_have) {
      mode_ = offsets_known_ ? Mode::kReady : Mode::kHomingRequired;
      rest_at_estimate();
    }
    if (s.homed_now) enter_enabled(s.theta);  // the sequence leaves the drives enabled, holding
    if (in.jog.keepalive) last_keepalive_ = now_;
    s.estop = in.emergency_stop;
    handle_command(in, out.reply, out.motion_reply, s.estop);
    if (in.shutdown && (mode_ == Mode::kEnabled || mode_ == Mode::kMoving || enable_pending_)) {
      // The application disables the drives itself (ControllerNode::request_shutdown): to ready
      // at once, whatever moves, so that the drives leaving Operation enabled is no fault.
      mode_ = Mode::kReady;
      enable_pending_ = false;
      jog_stopping_ = false;
      rest_at_estimate();
      cancel_validation(out.motion_reply, Refusal::kNotEnabled);
    }
    if (mode_ == Mode::kReady && enable_pending_) {
      bool all_enabled = true;
      for (const auto& a : in.axis) all_enabled = all_enabled && a.drive == DriveStatus::kEnabled;
      if (all_enabled) {
        // With a holding brake the drives release it as they enable; the gravity torque holds
        // the joint meanwhile and nothing moves until the release time has passed.
        if (all_enabled_since_ < 0) all_enabled_since_ = now_;
        if (now_ - all_enabled_since_ >= brake_release_wait()) enter_enabled(s.theta);
      } else if (now_ - enable_started_ > cfg_.enable_timeout) {
        s.enable_timeout = true;
        enable_pending_ = false;
      }
    }
    if (planner_.busy()) {
      advance_planning(out.motion_reply);
    } else if (validator_.busy()) {
      advance_validation(out.motion_reply);
    }
  }

  // 4. Desired state, 5. its inverse kinematics and rates (and the feedforward's), with the motor
  // torques of each motion: one fused model evaluation per state.
  void desired_motion_stage(const ControllerInput<S>& in, StepState& s) noexcept {
    s.keepalive_ok = seconds<S>(now_ - last_keepalive_) <= cfg_.jog.keepalive_timeout;
    const bool in_fault = mode_ == Mode::kFault;  // a jog under a hold reaction ramps to rest
    if (recovering_) {
      recovery_step(in, s.keepalive_ok && !in_fault, s.dt);
    } else {
      update_desired(in, s.keepalive_ok && !in_fault, s.dt);
    }

    if (recovering_) {
      theta_d_ = recovery_jog_.theta();
      thetadot_d_ = recovery_jog_.rate();
      thetaddot_d_.setZero();
    } else {
      // With a lead sample its torques are the feedforward: this state's would be overwritten.
      s.traj_fail =
          !desired_motion(desired_, theta_d_, thetadot_d_, thetaddot_d_, s.tau_f, !lead_valid_);
    }
    if (s.traj_fail) {  // keep the last good theta_d, at rest
      thetadot_d_.setZero();
      thetaddot_d_.setZero();
    }
    // The gravity torque at the measured pose: what holds the joint while it is held after a
    // fault, while the drives come back, and while recovering (zero without a pose).
    s.resume_hold =
        mode_ == Mode::kReady && enable_pending_ && (resuming_ || cfg_.parameters.brake.fitted);
    s.fault_hold = mode_ == Mode::kFault && source_ == Source::kHold;
    if (s.resume_hold || s.fault_hold || recovering_) s.gravity = gravity_at_estimate();
    if (!recovering_ && !s.traj_fail && lead_valid_)
      s.traj_fail = !lead_torques(desired_lead_, s.tau_f);
  }

  // 6. Feedforward.
  void feedforward(StepState& s) noexcept {
    s.driving = driving_now();
    ff_.setZero();
    if (cfg_.feedforward && s.driving && !s.traj_fail) ff_ = s.tau_f;
    if (s.driving && (s.fault_hold || recovering_)) ff_ = s.gravity;
  }

  // 7. PID and limits.
  void pid(StepState& s) noexcept {
    s.limit = torque_limit();
    const S limit = s.limit;
    // The PID's gains ramp in after a resume (no jerk from an error that built up meanwhile).
    const S ramp = ramping_
                       ? std::clamp(seconds<S>(now_ - ramp_started_) / cfg_.resume_ramp, S(0), S(1))
                       : S(1);
    if (ramping_ && ramp >= S(1)) ramping_ = false;
    for (std::size_t i = 0; i < 3; ++i) {
      const int k = static_cast<int>(i);
      PidGains<S> g = cfg_.gains[i];
      g.kp *= ramp;
      g.ki *= ramp;
      g.kd *= ramp;
      // Recovering: a low PID torque on top of the gravity torque (recovery.hpp).
      const S pid_ff = recovering_ ? S(0) : ff_[k];
      const S pid_limit = recovering_ ? std::min(limit, cfg_.recovery.pid_torque) : limit;
      auto t = pid_[i].update(g, theta_d_[k], thetadot_d_[k], observer_[i].theta(),
                              observer_[i].rate(), pid_ff, pid_limit, s.dt, s.driving);
      if (recovering_) {
        t.output = std::clamp(t.output + ff_[k], -limit, limit);
        t.saturated = false;  // the recovery clamp is by design, not a torque fault
      }
      torque_[i] = s.driving ? t.output : S(0);
      if (!s.driving) pid_[i].reset();
      s.saturated[i] = t.saturated;
    }
  }

  // 8. Supervisor.
  void supervise(const ControllerInput<S>& in, ControllerOutput<S>& out, StepState& s) noexcept {
    SupervisorInput<S>& si = si_;  // every field is set below
    for (std::size_t i = 0; i < 3; ++i) {
      auto& a = si.axis[i];
      const AxisFeedback<S>& fb = in.axis[i];
      a.fresh = fb.fresh;
      a.drive_fault = fb.drive == DriveStatus::kFault;
      a.drive_enabled = fb.drive == DriveStatus::kEnabled;
      a.powered = fb.drive == DriveStatus::kEnabled || fb.drive == DriveStatus::kQuickStop;
      a.heartbeat_ok = fb.heartbeat_ok;
      a.emcy_code = fb.emcy_code;
      a.statusword = fb.statusword;
      a.thetadot = rate_[i].rate();
      a.torque_saturated = s.driving && s.saturated[i];
      a.current_valid = fb.current_valid;
      a.current = fb.current;
    }
    si.cycle = cycle_;
    si.drives_configured = in.drives_configured && mode_ != Mode::kConfiguring;
    si.drives_expected_enabled = mode_ == Mode::kEnabled || mode_ == Mode::kMoving;
    si.emergency_stop = s.estop;
    si.keepalive_lost = source_ == Source::kJog && !s.keepalive_ok && mode_ == Mode::kMoving;
    // The pose faults only under q-space control: disabled, the pose drives nothing, and
    // recovering, the controller works in motor space until the pose is valid.
    const bool q_space = (mode_ == Mode::kEnabled || mode_ == Mode::kMoving) && !recovering_;
    si.workspace_ok = !q_space || !s.all_have || !s.kin_ok || s.in_workspace;
    si.kinematics_ok = !q_space || !s.all_have || s.kin_ok;
    si.a_margin = q_space ? a_margin_ : S(1);
    si.b_margin = q_space ? b_margin_ : S(1);
    si.overrun = in.overrun;
    si.enable_timeout = s.enable_timeout;
    si.trajectory_failure = s.traj_fail && s.driving;
    if (!offsets_known_ || mode_ == Mode::kHoming) {
      // theta is not calibrated yet (and jumps when a drive homes): no pose-based supervision.
      si.workspace_ok = si.kinematics_ok = true;
      si.a_margin = si.b_margin = S(1);
      for (auto& a : si.axis) a.thetadot = S(0);
    }
    out.new_fault = sup_.check(si) > 0;
    if (mode_ == Mode::kHoming && in.homing_fault != FaultCode::kNone &&
        sup_.latch(in.homing_fault, in.homing_fault_axis, cycle_, 0))
      out.new_fault = true;
    if (sup_.faulted() && mode_ != Mode::kFault) {
      cancel_validation(out.motion_reply, Refusal::kFaultActive);
      enter_fault(s.theta);
    }
  }

  // 9. Outputs: the supervisor's reaction has the final say.
  void outputs(const ControllerInput<S>& in, ControllerOutput<S>& out,
               const StepState& s) noexcept {
    const S limit = s.limit;
    const FaultReaction reaction = sup_.reaction();
    for (std::size_t i = 0; i < 3; ++i) {
      DriveRequest req = DriveRequest::kDisable;
      S tau = S(0);
      switch (mode_) {
        case Mode::kEnabled:
        case Mode::kMoving:
          req = DriveRequest::kEnable;
          tau = torque_[i];
          break;
        case Mode::kHoming:  // the sequence runs the drives and leaves them enabled, holding
          req = DriveRequest::kEnable;
          break;
        case Mode::kReady:
          req = enable_pending_                           ? DriveRequest::kEnable
                : in.axis[i].drive == DriveStatus::kFault ? DriveRequest::kFaultReset
                                                          : DriveRequest::kDisable;
          // Coming back: each drive takes the gravity torque from the moment it is enabled.
          if (s.resume_hold && in.axis[i].drive == DriveStatus::kEnabled)
            tau = s.gravity[static_cast<int>(i)];
          break;
        case Mode::kFault:
          if (user_disabled_ || reaction == FaultReaction::kDisable) {
            req = DriveRequest::kDisable;
          } else if (reaction == FaultReaction::kQuickStop) {
            req = DriveRequest::kQuickStop;
          } else {
            req = DriveRequest::kEnable;  // hold
            tau = torque_[i];
          }
          break;
        default:
          break;
      }
      out.drive[i] = req;
      out.torque[i] = std::isfinite(tau) ? std::clamp(tau, -limit, limit) : S(0);
    }
    if (!driving_now()) rest_at_estimate();
    out.mode = mode_;
    out.reaction = reaction;
    out.fault_count = static_cast<std::uint8_t>(sup_.count());
    // Only the latched ones (controller_io.hpp), not the whole array of records every cycle.
    std::copy_n(sup_.faults().begin(), sup_.count(), out.faults.begin());
    out.q_estimate = q_est_;
    out.recovery = RecoveryStatus<S>{recovering_, recovering_ ? pose_cause_ : FaultCode::kNone,
                                     a_margin_, b_margin_};
    out.unpowered_motion = sup_.unpowered_motion();
  }

  enum class Source : std::uint8_t { kHold, kPlayer, kJog };

  bool table_in_use() const noexcept {
    return (player_.kind() == MotionKind::kTable && source_ == Source::kPlayer) ||
           (validator_.busy() && validator_.motion().kind() == MotionKind::kTable) ||
           (planner_.busy() && planner_.kind() == MotionKind::kTable);
  }

  bool driving_mode() const noexcept {
    return mode_ == Mode::kEnabled || mode_ == Mode::kMoving ||
           (mode_ == Mode::kFault && sup_.reaction() == FaultReaction::kHold && !user_disabled_);
  }
  bool driving_now() const noexcept { return driving_mode(); }

  S torque_limit() const noexcept {
    const S from_current = cfg_.parameters.current_limit * cfg_.parameters.motor.torque_constant;
    return from_current > S(0) ? std::min(cfg_.torque_limit, from_current) : cfg_.torque_limit;
  }

  S rel_time() const noexcept { return seconds<S>(now_ - motion_t0_); }

  void rest_at_estimate() noexcept {
    desired_ = TrajectorySample<S>{};
    desired_.q = q_est_;
    source_ = Source::kHold;
    phase_ = MotionPhase::kIdle;
  }

  Nanos brake_release_wait() const noexcept {
    const auto& b = cfg_.parameters.brake;
    // Through 32-bit microseconds: a float to 64-bit conversion is a soft-double call on the MCU.
    return b.fitted ? Nanos(static_cast<std::int32_t>(b.release_time * S(1e6))) * Nanos(1000)
                    : Nanos(0);
  }

  // The model's motor torques holding the measured pose at rest; zero without a pose or near a
  // singularity, where the estimate may sit on another branch and its torques mean nothing.
  Vec3<S> gravity_at_estimate() const noexcept {
    if (!kin_ok_ || pose_cause_ == FaultCode::kKinematicsFailure ||
        pose_cause_ == FaultCode::kSingularity)
      return Vec3<S>::Zero();
    const Vec3<S> rest = Vec3<S>::Zero();
    const auto id = model::inverse_dynamics(dyn_, q_est_, rest, rest);
    if (id.status != model::KinStatus::kOk || !id.tau_motor.allFinite()) return Vec3<S>::Zero();
    return id.tau_motor;
  }

  void enter_enabled(const Vec3<S>& theta) noexcept {
    mode_ = Mode::kEnabled;
    sup_.clear_unpowered_motion();  // the drives hold the joint again: what fell is seen
    enable_pending_ = false;
    all_enabled_since_ = -1;
    rest_at_estimate();
    for (auto& p : pid_) p.reset();
    ramping_ = resuming_;
    ramp_started_ = now_;
    resuming_ = false;
    recovering_ = false;
    if (pose_cause_ != FaultCode::kNone) start_recovery(theta);
  }

  // Hold the measured motor angles and accept only motor-space jogs (recovery.hpp).
  void start_recovery(const Vec3<S>& theta) noexcept {
    recovering_ = true;
    recovery_jog_.start(theta);
    source_ = Source::kHold;
    jog_stopping_ = false;
    if (mode_ == Mode::kMoving) mode_ = Mode::kEnabled;
  }

  void recovery_step(const ControllerInput<S>& in, bool jog_allowed, S dt) noexcept {
    if ((mode_ == Mode::kEnabled || mode_ == Mode::kMoving) &&
        recovery_over(pose_cause_,
                      within_workspace_by(cfg_.workspace, q_est_, cfg_.recovery.exit_margin))) {
      // The pose is valid again, with the exit margin: q-space control resumes at the measured
      // pose.
      recovering_ = false;
      rest_at_estimate();
      mode_ = Mode::kEnabled;
      update_desired(in, false, dt);
      return;
    }
    const bool run =
        source_ == Source::kJog && mode_ == Mode::kMoving && jog_allowed && !jog_stopping_;
    recovery_jog_.step(in.jog.setpoint, run, cfg_.recovery, dt);
    if (source_ == Source::kJog && !run && recovery_jog_.at_rest()) {
      source_ = Source::kHold;
      if (mode_ == Mode::kMoving) mode_ = Mode::kEnabled;
    }
  }

  void enter_fault(const Vec3<S>& theta) noexcept {
    mode_ = Mode::kFault;
    enable_pending_ = false;
    all_enabled_since_ = -1;
    if (sup_.reaction() != FaultReaction::kHold) return;
    // Without a pose, or near a singularity, the q-space hold is not to be trusted (the IK may
    // take another branch): hold the measured motor angles instead.
    if (!recovering_ &&
        (pose_cause_ == FaultCode::kKinematicsFailure || pose_cause_ == FaultCode::kSingularity)) {
      start_recovery(theta);
      return;
    }
    // Hold: bring the desired motion to rest smoothly, then hold there with the drives enabled.
    if (source_ == Source::kPlayer) {
      if (player_.stop_at(rel_time(), cfg_.motion) != PlanStatus::kOk) {
        desired_.qdot.setZero();
        desired_.qddot.setZero();
        source_ = Source::kHold;
      }
    } else if (source_ == Source::kJog) {
      jog_stopping_ = true;
    }
  }

  // theta_d and its rates for a desired q-space state (and its motor torques if `torques`);
  // false if the IK or a rate failed. The fused evaluation (model inverse_dynamics.hpp): IK, the
  // rates and the motor torques of the motion from one set of sines and cosines, with the
  // parameter set's constants built once (dyn_). Outputs are written only on success.
  bool desired_motion(const TrajectorySample<S>& d, Vec3<S>& th, Vec3<S>& thd, Vec3<S>& thdd,
                      Vec3<S>& tau_motor, bool torques) const noexcept {
    const auto id =
        model::inverse_dynamics(dyn_, d.q, d.qdot, d.qddot, model::IdParts{true, torques, false});
    if (!motion_ok(id)) return false;
    th = id.theta;
    thd = id.thetadot;
    thdd = id.thetaddot;
    tau_motor = id.tau_motor;
    return true;
  }
  // The motor torques of the feedforward's lead sample (its theta is not needed); false as above.
  bool lead_torques(const TrajectorySample<S>& d, Vec3<S>& tau_motor) const noexcept {
    const auto id =
        model::inverse_dynamics(dyn_, d.q, d.qdot, d.qddot, model::IdParts{false, true, false});
    if (!motion_ok(id)) return false;
    tau_motor = id.tau_motor;
    return true;
  }
  static bool motion_ok(const model::InverseDynamics<S>& id) noexcept {
    return id.status == model::KinStatus::kOk && id.thetadot.allFinite() &&
           id.thetaddot.allFinite() && id.tau_motor.allFinite();
  }

  void update_desired(const ControllerInput<S>& in, bool jog_allowed, S dt) noexcept {
    lead_valid_ = false;
    if (source_ == Source::kPlayer) {
      const auto smp = player_.sample(rel_time());
      desired_ = smp.s;
      phase_ = smp.phase;
      if (cfg_.feedforward_lead > 0 && smp.phase != MotionPhase::kDone) {
        desired_lead_ = player_.sample(rel_time() + seconds<S>(cfg_.feedforward_lead)).s;
        lead_valid_ = true;
      }
      if (smp.phase == MotionPhase::kDone) {
        desired_.qdot.setZero();
        desired_.qddot.setZero();
        source_ = Source::kHold;
        if (mode_ == Mode::kMoving) mode_ = Mode::kEnabled;
      }
    } else if (source_ == Source::kJog) {
      const bool run = jog_allowed && !jog_stopping_;
      const Vec3<S> sp = run ? in.jog.setpoint : Vec3<S>::Zero();
      const model::Mat3<S> j = model::jacobians(theta_d_, desired_.q).J;
      // Brake an axis whose stopping point (v^2 / 2a ahead) would leave the workspace.
      bool stop[3] = {false, false, false};
      const TrajectorySample<S>& js = jog_.state();
      const S a = cfg_.jog.acceleration;
      bool any = false;
      for (int i = 0; i < 3; ++i) {
        Vec3<S> ahead = js.q;
        const S v = js.qdot[i];
        const S dir = v > S(0) ? S(1) : (v < S(0) ? S(-1) : S(0));
        ahead[i] += v * std::abs(v) / (S(2) * a) + v * dt * S(2) + dir * cfg_.jog.boundary_margin;
        stop[i] = !within_workspace(cfg_.workspace, ahead);
        any = any || stop[i];
      }
      if (jog_.frame() == JogFrame::kMotor && any) stop[0] = stop[1] = stop[2] = true;
      desired_ = jog_.step(sp, run, stop, j, cfg_.jog, dt);
      phase_ = MotionPhase::kMain;
      if (!run && jog_.at_rest()) {
        desired_.qdot.setZero();
        desired_.qddot.setZero();
        source_ = Source::kHold;
        phase_ = MotionPhase::kDone;
        if (mode_ == Mode::kMoving) mode_ = Mode::kEnabled;
      }
    }
  }

  void reply(CommandReply& r, const HostCommand<S>& c, Refusal why) noexcept {
    r.valid = true;
    r.command = c.type;
    r.id = c.id;
    r.accepted = why == Refusal::kNone;
    r.refusal = why;
  }

  // A pending validation ends with a refusal when the controller leaves the enabled mode.
  void cancel_validation(CommandReply& r, Refusal why) noexcept {
    if (planner_.busy()) {
      planner_.cancel();
      reply(r, plan_command_, why);
      return;
    }
    if (!validator_.busy()) return;
    validator_.cancel();
    reply(r, validator_.command(), why);
  }

  void handle_command(const ControllerInput<S>& in, CommandReply& r, CommandReply& motion_r,
                      bool& estop) noexcept {
    const HostCommand<S>& c = in.command;
    if (c.type == CommandType::kNone) return;
    Refusal why = admit(mode_, c.type, enable_pending_);
    if (why == Refusal::kNone && planning() && starts_motion(c.type)) why = Refusal::kBusy;
    // Recovering: only a motor-space jog moves the joint.
    if (why == Refusal::kNone && recovering_ && starts_motion(c.type) &&
        !(c.type == CommandType::kJog && c.jog_frame == JogFrame::kMotor))
      why = pose_cause_ == FaultCode::kWorkspaceLimit ? Refusal::kOutOfWorkspace
                                                      : Refusal::kNearSingularity;
    if (why != Refusal::kNone) return reply(r, c, why);
    switch (c.type) {
      case CommandType::kEmergencyStop:
        estop = true;
        break;
      case CommandType::kEnable:
        enable_pending_ = true;
        enable_started_ = now_;
        break;
      case CommandType::kDisable:
        if (mode_ == Mode::kFault) user_disabled_ = true;
        if (mode_ == Mode::kEnabled) mode_ = Mode::kReady;
        if (mode_ == Mode::kHoming) mode_ = offsets_known_ ? Mode::kReady : Mode::kHomingRequired;
        enable_pending_ = false;
        cancel_validation(motion_r, Refusal::kNotEnabled);
        break;
      case CommandType::kReset: {
        const bool hold_only = sup_.reaction() == FaultReaction::kHold && !user_disabled_;
        sup_.reset();
        user_disabled_ = false;
        if (hold_only) {
          mode_ = source_ == Source::kHold ? Mode::kEnabled : Mode::kMoving;
          if (!recovering_ && pose_cause_ != FaultCode::kNone) start_recovery(theta_d_);
        } else {
          mode_ = offsets_known_ ? Mode::kReady : Mode::kHomingRequired;
          rest_at_estimate();
          recovering_ = false;
          resuming_ = true;
          // Drives still powered (quick stop active, or enabled) come straight back: letting
          // them drop to disabled first would let the joint fall.
          bool powered = true;
          for (const auto& a : in.axis)
            powered =
                powered && (a.drive == DriveStatus::kEnabled || a.drive == DriveStatus::kQuickStop);
          if (powered) {
            enable_pending_ = true;
            enable_started_ = now_;
          }
        }
        break;
      }
      case CommandType::kHome:
        mode_ = Mode::kHoming;
        break;
      case CommandType::kStop:
        if (source_ == Source::kPlayer) {
          if (player_.stop_at(rel_time(), cfg_.motion) != PlanStatus::kOk)
            why = Refusal::kInfeasible;
        } else {
          jog_stopping_ = true;
        }
        break;
      case CommandType::kJog:
        if (recovering_) {  // the motor-space jog of recovery.hpp, from where it holds
          source_ = Source::kJog;
          mode_ = Mode::kMoving;
          last_keepalive_ = now_;
          break;
        }
        jog_.start(desired_, c.jog_frame);
        jog_stopping_ = false;
        source_ = Source::kJog;
        mode_ = Mode::kMoving;
        last_keepalive_ = now_;
        break;
      default:
        why = plan(c);
        if (why == Refusal::kNone) return;  // the reply comes when validation ends
        break;
    }
    reply(r, c, why);
  }

  // Starts the planning (O(1) here; advance_planning does the work, cycle by cycle).
  Refusal plan(const HostCommand<S>& c) noexcept {
    PlanStatus st = PlanStatus::kInvalidInput;
    switch (c.type) {
      case CommandType::kMoveTo:
        if (!c.target.allFinite()) return Refusal::kInvalidArgument;
        if (!within_workspace(cfg_.workspace, c.target)) return Refusal::kOutOfWorkspace;
        if (!std::isfinite(c.duration) || c.duration < S(0)) return Refusal::kInvalidArgument;
        st = planner_.start_move(desired_, c.target, cfg_.motion, c.duration);
        break;
      case CommandType::kRunPaper:
        st = planner_.start_main(MotionKind::kPaper, nullptr, desired_, cfg_.motion,
                                 kPaperTrajectoryDuration<S>);
        break;
      case CommandType::kRunTable:
        if (!table_.loaded() || table_open_) return Refusal::kNoTable;
        st = planner_.start_main(MotionKind::kTable, &table_, desired_, cfg_.motion,
                                 table_.duration());
        break;
      default:
        return Refusal::kInvalidArgument;
    }
    if (st != PlanStatus::kOk) return Refusal::kInfeasible;
    plan_command_ = c;
    return Refusal::kNone;
  }

  // plan_candidates_per_cycle checks of the plan; once planned, the validation starts next cycle.
  void advance_planning(CommandReply& r) noexcept {
    const auto progress =
        planner_.advance(std::max(1, cfg_.plan_candidates_per_cycle), validator_.motion(), S(0));
    if (progress == Planner::Progress::kDone) {
      validator_.start(plan_command_);
    } else if (progress == Planner::Progress::kFailed) {
      reply(r, plan_command_,
            planner_.status() == PlanStatus::kTooShort ? Refusal::kDurationTooShort
                                                       : Refusal::kInfeasible);
    }
  }

  // The motion starts in the cycle its validation passes (the desired state is at rest meanwhile).
  void advance_validation(CommandReply& r) noexcept {
    const auto progress = validator_.advance(cfg_);
    if (progress != Validator::Progress::kPassed && progress != Validator::Progress::kFailed)
      return;
    reply(r, validator_.command(), validator_.refusal());
    if (progress == Validator::Progress::kFailed) return;
    player_ = validator_.motion();
    motion_t0_ = now_;
    source_ = Source::kPlayer;
    mode_ = Mode::kMoving;
  }

  void fill_telemetry(ControllerOutput<S>& out, const Vec3<S>& theta,
                      const Vec3<S>& thetadot) const noexcept {
    TelemetryRecord<S>& t = out.telemetry;
    t.cycle = cycle_;
    t.now_ns = now_;
    t.mode = mode_;
    t.phase = phase_;
    t.reaction = sup_.reaction();
    t.fault_count = static_cast<std::uint8_t>(sup_.count());
    t.first_fault = sup_.count() ? sup_.fault(0).code : FaultCode::kNone;
    for (int i = 0; i < 3; ++i) {
      const auto u = static_cast<std::size_t>(i);
      t.q_desired[u] = desired_.q[i];
      t.q_estimate[u] = q_est_[i];
      t.theta_desired[u] = theta_d_[i];
      t.theta[u] = theta[i];
      t.thetadot_desired[u] = thetadot_d_[i];
      t.thetadot[u] = thetadot[i];
      t.torque[u] = out.torque[u];
      t.torque_feedforward[u] = ff_[i];
    }
    t.a_margin = a_margin_;
    t.b_margin = b_margin_;
    t.fk_iterations = fk_iterations_;
    const auto& ctl = timing_.stage(TimingStage::kControl);
    t.control_ns_max = ctl.max();
    t.control_ns_p99 = ctl.p99();
    t.jitter_ns_max = std::max(timing_.jitter().max(), -timing_.jitter().min());
    t.jitter_ns_p99 = timing_.jitter().p99();
    t.deadline_misses = static_cast<std::uint32_t>(timing_.deadline_misses());
  }

  Config cfg_;
  model::DynamicsModel<S> dyn_{};  // cfg_.parameters' constants for the fused model evaluation
  Supervisor<S> sup_{};
  SupervisorInput<S> si_{};  // the supervisor's input, filled in every step (no copy of defaults)
  CycleTiming timing_{};
  Table table_{};
  Player player_{};
  Validator validator_{};
  Planner planner_{};
  HostCommand<S> plan_command_{};  // the motion command being planned
  JogGenerator<S> jog_{};
  std::array<Pid<S>, 3> pid_{};
  std::array<RateFilter<S>, 3> rate_{};          // model-free rate: the supervisor's speed check
  std::array<MotionObserver<S>, 3> observer_{};  // angle and rate the PID acts on
  std::array<S, 3> theta_{}, torque_{};
  std::array<bool, 3> have_{};
  Vec3<S> q_est_ = Vec3<S>::Zero();
  model::PoseTrig<S> q_est_trig_{};  // the last pose estimate's sines and cosines (its seed)
  Vec3<S> theta_d_ = Vec3<S>::Zero(), thetadot_d_ = Vec3<S>::Zero(), thetaddot_d_ = Vec3<S>::Zero(),
          ff_ = Vec3<S>::Zero();
  S a_margin_ = S(1), b_margin_ = S(1);
  FaultCode pose_cause_ = FaultCode::kNone;  // why the pose is not valid (recovery.hpp), or none
  bool kin_ok_ = false;                      // q_est_ is this cycle's pose on the home branch
  MotorSpaceJog<S> recovery_jog_{};
  bool recovering_ = false;
  bool resuming_ = false;  // the next enable follows a fault: torque from gravity, gains ramped
  bool ramping_ = false;
  Nanos ramp_started_ = 0, all_enabled_since_ = -1;
  std::uint8_t fk_iterations_ = 0;
  TrajectorySample<S> desired_{}, desired_lead_{};
  bool lead_valid_ = false;
  Source source_ = Source::kHold;
  MotionPhase phase_ = MotionPhase::kIdle;
  Mode mode_ = Mode::kBoot;
  bool offsets_known_ = true;
  std::uint64_t cycle_ = 0;
  // Longest gap a step integrates (see begin_step()): the longest the node's watches can be set
  // to ride out (hip-firmware --drive-heartbeat-timeout-ms and --missing-tpdo-cycles, up to
  // 1000 ms). A shorter clamp read the motion over a longer gap as a proportionally higher rate:
  // a 100 ms freeze of the controller process mid-move, under the bench's 200 ms watches, tripped
  // overspeed at 20 periods on a joint that moved at its planned speed.
  static constexpr S kMaxStepGapPeriods = S(1000);
  Nanos now_ = 0, motion_t0_ = 0, enable_started_ = 0, last_keepalive_ = 0;
  bool enable_pending_ = false, user_disabled_ = false, jog_stopping_ = false;
  bool table_open_ = false;  // an upload is in progress (table_begin .. table_finish)
};

}  // namespace hip::control
