// sim/runner/scenarios.cpp: see scenarios.hpp. Each scenario is a function of the table at the
// bottom; they share the run harness (ScenarioRun) and the host's recovery steps.
#include "sim/runner/scenarios.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "firmware/canopen/cia301.hpp"
#include "firmware/canopen/cia402.hpp"
#include "firmware/control/fault_codes.hpp"
#include "sim/runner/fault_scenario.hpp"
#include "sim/runner/lockstep_runner.hpp"
#include "sim/runner/paper_run.hpp"
#include "sim/runner/scenario_master_loss.hpp"
#include "sim/runner/telemetry_log.hpp"

namespace hip::sim::runner {

namespace {

constexpr double kRadToDeg = 57.295779513082320876798154814105;
using control::CommandType;
using control::Mode;

// The pose each scenario holds when the fault comes: tilted, so that gravity loads every axis.
const Eigen::Vector3d kHeldPose(0.15, 0.25, 0.1);

// One scenario's lockstep run: the faults latched (in order) and the largest excursion of the
// true pose from the pose at the fault, from mark_fault() on.
class ScenarioRun {
 public:
  explicit ScenarioRun(const ScenarioOptions& o,
                       const Eigen::Vector3d& q0 = Eigen::Vector3d::Zero())
      : runner_(options(o, q0)) {
    runner_.on_cycle = [this](LockstepRunner& r) { observe(r); };
  }

  static LockstepOptions options(const ScenarioOptions& o, const Eigen::Vector3d& q0) {
    LockstepOptions lo = paper_options(o.parameters, o.parameters, true);
    lo.seed = o.seed;
    lo.q0 = q0;
    lo.record_bus = false;
    lo.record_telemetry = false;
    return lo;
  }

  LockstepRunner& r() { return runner_; }
  const auto& controller() { return runner_.node().controller(); }
  Mode mode() { return controller().mode(); }
  const auto& output() { return runner_.node().output(); }

  void run_s(double s) { runner_.run(static_cast<int>(std::lround(s * 1e3))); }
  void until(const std::function<bool()>& done, double max_s, const std::string& what) {
    runner_.run_until(done, static_cast<int>(std::lround(max_s * 1e3)), what);
  }
  // A host command, then the cycles until its reply (the status a user sees on hipctl).
  bool command(CommandType c, const Eigen::Vector3d& target = Eigen::Vector3d::Zero(),
               control::JogFrame frame = control::JogFrame::kPlatform) {
    runner_.host().command(c, target, frame);
    runner_.run(3);
    return runner_.host().last_reply().accepted;
  }

  // Bring-up, then a move to the held pose, settled.
  void to_held_pose() {
    runner_.bring_up();
    runner_.host().command(CommandType::kMoveTo, kHeldPose);
    until([&] { return runner_.host().last_motion_reply().valid; }, 1.0, "the move's validation");
    if (!runner_.host().last_motion_reply().accepted)
      throw std::runtime_error("scenario: the move to the held pose was refused");
    until([&] { return mode() == Mode::kEnabled; }, 10.0, "the move to the held pose");
    run_s(0.3);
  }

  // From the recovery's end on: how far inside the workspace the pose was handed over to q-space
  // control, and the closest it came to a limit afterwards (the sag recovery.hpp's margin absorbs).
  void mark_recovery_over() {
    exit_edge_ = edge_distance();
    closest_edge_ = exit_edge_;
    after_recovery_ = true;
  }
  double exit_edge() const { return exit_edge_; }
  double closest_edge() const { return closest_edge_; }

  void mark_fault() {
    q_fault_ = runner_.plant().q();
    tracking_ = true;
  }
  void stop_tracking() { tracking_ = false; }

  bool drives_enabled() {
    for (int i = 0; i < 3; ++i)
      if (canopen::cia402::decode_state(runner_.drive(i).statusword()) !=
          canopen::cia402::State::kOperationEnabled)
        return false;
    return true;
  }
  // Enabled, the drives in Operation enabled, nothing latched, not recovering: held.
  bool held() {
    return mode() == Mode::kEnabled && drives_enabled() && controller().supervisor().count() == 0 &&
           !output().recovery.active;
  }

  // reset, and enable if the reset left the drives disabled; then held for 0.5 s.
  bool reset_and_enable() {
    command(CommandType::kReset);
    run_s(0.2);
    if (mode() == Mode::kReady) {
      command(CommandType::kEnable);
      until([&] { return mode() != Mode::kReady; }, 2.0, "the enable after the reset");
    }
    run_s(0.5);
    return held();
  }

  ScenarioResult result(bool recovered, std::string note) const {
    ScenarioResult res;
    res.pose_drift_deg = drift_ * kRadToDeg;
    res.recovered = recovered;
    res.faults = faults_;
    res.note = std::move(note);
    return res;
  }

 private:
  void observe(LockstepRunner& r) {
    const auto& sup = r.node().controller().supervisor();
    for (std::size_t k = 0; k < sup.count(); ++k) {
      const auto code = sup.fault(k).code;
      const std::string name(control::fault_name(code));
      if (std::find(seen_.begin(), seen_.end(), code) == seen_.end()) {
        seen_.push_back(code);
        faults_.push_back(name);
      }
    }
    if (sup.count() == 0) seen_.clear();  // a reset: the same fault again is listed again
    if (tracking_) drift_ = std::max(drift_, orientation_error(q_fault_, r.plant().q()));
    if (after_recovery_) closest_edge_ = std::min(closest_edge_, edge_distance());
  }

  // rad from the estimated pose to the nearest workspace limit (negative: outside).
  double edge_distance() {
    const auto& l = controller().config().workspace;
    const auto& q = output().q_estimate;
    return std::min({q[0] - l.alpha_min, l.alpha_max - q[0], q[1] - l.beta_min, l.beta_max - q[1],
                     q[2] - l.gamma_min, l.gamma_max - q[2]});
  }

  LockstepRunner runner_;
  Eigen::Vector3d q_fault_ = Eigen::Vector3d::Zero();
  bool tracking_ = false;
  double drift_ = 0;
  bool after_recovery_ = false;
  double exit_edge_ = 0, closest_edge_ = 0;
  std::vector<control::FaultCode> seen_;
  std::vector<std::string> faults_;
};

// estop-reset: the e-stop command while holding a tilted pose; hold reaction (drives enabled,
// gravity torque + PID); release, reset, enable if needed.
ScenarioResult estop_reset(const ScenarioOptions& o) {
  ScenarioRun s(o);
  s.to_held_pose();
  s.mark_fault();
  s.r().host().emergency_stop(true);
  s.run_s(0.5);
  const bool held_in_fault = s.mode() == Mode::kFault && s.drives_enabled();
  s.r().host().emergency_stop(false);
  const bool ok = s.reset_and_enable();
  return s.result(ok && held_in_fault, held_in_fault
                                           ? "held with the drives enabled; reset back to enabled"
                                           : "the drives left Operation enabled during the e-stop");
}

// drive-fault: drive 1 reports undervoltage (EMCY 0x3220, Fault): disable reaction; the brake
// holds if fitted, else the joint drops until the drives come back. The cause clears after 0.3 s,
// then reset and enable (the torque from the gravity value at the pose it is in).
ScenarioResult drive_fault(const ScenarioOptions& o) {
  ScenarioRun s(o);
  s.to_held_pose();
  s.mark_fault();
  s.r().drive(0).inject(epos::Fault::kUndervoltage);
  s.run_s(0.3);
  s.r().drive(0).inject(epos::Fault::kUndervoltage, false);
  s.run_s(0.05);
  const bool ok = s.reset_and_enable();
  return s.result(ok, o.parameters.brake.fitted
                          ? "disabled, the brake held; reset and enable resumed"
                          : "disabled, no brake: the joint dropped until enabled again");
}

// heartbeat-loss: drive 2's heartbeats are lost for 0.2 s (its TPDOs still arrive): hold
// reaction; the heartbeats return, reset.
ScenarioResult heartbeat_loss(const ScenarioOptions& o) {
  ScenarioRun s(o);
  s.to_held_pose();
  hal::FaultRule drop;
  drop.match = {canopen::cob::kHeartbeat + 2, hal::kStdIdMask, false, true};
  drop.decision.action = hal::FaultAction::kDrop;
  drop.count = 20;  // 20 heartbeats of 10 ms: beyond the master's 50 ms consumer timeout
  if (!s.r().faults().add(drop)) throw std::runtime_error("scenario: the drop rule was not added");
  s.mark_fault();
  s.run_s(0.4);
  const bool held_in_fault = s.mode() == Mode::kFault && s.drives_enabled();
  const bool ok = s.reset_and_enable();
  return s.result(ok && held_in_fault,
                  "held with the drives enabled while the heartbeats were lost");
}

// The host's part of recovery: jog one motor at a time toward its home angle (theta = 0 at the
// home pose) in the motor frame, as a person at hipctl jog would, until the controller leaves
// recovery; each motor at most `per_motor_s`.
bool jog_out_of_recovery(ScenarioRun& s, double rate, double per_motor_s) {
  for (int pass = 0; pass < 2 && s.output().recovery.active; ++pass) {
    for (int i = 0; i < 3 && s.output().recovery.active; ++i) {
      const double th = s.output().telemetry.theta[static_cast<std::size_t>(i)];
      if (std::abs(th) < 0.01) continue;
      Eigen::Vector3d sp = Eigen::Vector3d::Zero();
      sp(i) = th > 0 ? -rate : rate;
      s.command(CommandType::kJog, sp, control::JogFrame::kMotor);
      s.r().host().jog(sp, true);
      for (int k = 0; k < static_cast<int>(per_motor_s * 1e3) && s.output().recovery.active; ++k) {
        const double now = s.output().telemetry.theta[static_cast<std::size_t>(i)];
        if (std::abs(now) < 0.01 || (now > 0) != (th > 0)) break;
        s.r().cycle();
      }
      if (!s.output().recovery.active) s.mark_recovery_over();
      // Let go (zero setpoint, still streaming), then stop the jog and end the stream.
      s.r().host().jog(Eigen::Vector3d::Zero(), true);
      s.run_s(0.3);
      s.command(CommandType::kStop);
      s.r().host().jog(Eigen::Vector3d::Zero(), false);
      s.run_s(0.3);
    }
  }
  return !s.output().recovery.active;
}

// singular-recovery: the joint lies where a drop left it, near the singularity every single-axis
// motion meets at 90 degrees (beta = 80 degrees: forward kinematics seeded at home does not
// reach it, kinematics_failure), on its brake, when the controller starts. Enable: the controller
// holds in motor space (the brake released under the gravity torque), refuses q-space motion, and
// the host jogs one motor at a time back toward home; q-space control resumes once the pose is
// valid with recovery.hpp's exit margin (the host jogs until then and no further); then a move
// home. pose_drift_deg here is the sag while the drives take over from the brake (until the
// recovery hold is established), not the jog back.
ScenarioResult singular_recovery(const ScenarioOptions& given) {
  ScenarioOptions o = given;
  o.parameters.brake.fitted = true;
  const Eigen::Vector3d dropped(0.0, 80.0 / kRadToDeg, 0.0);
  ScenarioRun s(o, dropped);
  const int max_boot = 6000;
  s.r().run_until([&] { return s.mode() == Mode::kReady || s.mode() == Mode::kFault; }, max_boot,
                  "the controller configured");
  s.mark_fault();
  if (s.mode() == Mode::kFault) s.command(CommandType::kReset);
  s.command(CommandType::kEnable);
  s.until([&] { return s.mode() != Mode::kReady; }, 2.0, "the enable in the dropped pose");
  s.run_s(0.5);
  s.stop_tracking();
  const bool in_recovery = s.output().recovery.active;
  const control::FaultCode seen = s.output().recovery.cause;
  const bool refused = !s.command(CommandType::kMoveTo, Eigen::Vector3d::Zero());
  const bool back = jog_out_of_recovery(s, 0.2, 8.0);
  bool home = false;
  if (back) {
    s.r().host().command(CommandType::kMoveTo, Eigen::Vector3d::Zero());
    s.until([&] { return s.r().host().last_motion_reply().valid; }, 1.0,
            "the move home's validation");
    if (s.r().host().last_motion_reply().accepted) {
      // The move is planned across cycles (the controller holds meanwhile), then runs.
      auto busy = [&] { return s.mode() == Mode::kMoving || s.r().node().controller().planning(); };
      for (int k = 0; k < 10000 && busy(); ++k) s.r().cycle();
      s.run_s(0.3);
      home = s.held() && orientation_error(s.r().plant().q(), Eigen::Vector3d::Zero()) < 0.01;
    }
  }
  return s.result(
      in_recovery && refused && back && home,
      fmt::format(
          "enabled near {}; recovery {}, q-space motion {}, jogged back {} (handed over {:.2f} deg "
          "inside the workspace, {:.2f} deg at the closest afterwards), moved home {}",
          control::fault_name(seen), in_recovery ? "entered" : "not entered",
          refused ? "refused" : "accepted", back ? "yes" : "no", s.exit_edge() * kRadToDeg,
          s.closest_edge() * kRadToDeg, home ? "yes" : "no"));
}

// The bus-level rows (scenario_reboot.cpp) take the paper run's lockstep options as they are.
LockstepOptions bus_level_options(const ScenarioOptions& o) {
  LockstepOptions lo = paper_options(o.parameters, o.parameters, true);
  lo.seed = o.seed;
  lo.record_bus = false;
  return lo;
}
ScenarioResult drive_reboot(const ScenarioOptions& o) {
  return run_drive_reboot(bus_level_options(o));
}
ScenarioResult master_restart(const ScenarioOptions& o) {
  return run_master_restart(bus_level_options(o));
}
ScenarioResult master_kill(const ScenarioOptions& o) {
  return run_master_kill(bus_level_options(o)).scenario;
}
ScenarioResult master_stall(const ScenarioOptions& o) {
  return run_master_stall(bus_level_options(o)).scenario;
}

constexpr Scenario kScenarios[] = {
    {"estop-reset", "e-stop while holding a tilted pose, reset, enable", estop_reset},
    {"drive-fault", "drive 1 undervoltage fault while holding, cause cleared, reset, enable",
     drive_fault},
    {"heartbeat-loss", "drive 2's heartbeats lost for 0.2 s while holding, reset", heartbeat_loss},
    {"singular-recovery",
     "enabled near the 90-degree singularity on the brake, motor jogs back, move home",
     singular_recovery},
    {"drive-reboot", "drive 2 reboots while holding; reconfigured, safe until reset + enable",
     drive_reboot},
    {"master-restart", "the firmware goes silent (killed) and a new one takes the drives over",
     master_restart},
    {"master-kill",
     "the firmware dies mid-move; the drives hold by themselves; a new one takes over",
     master_kill},
    {"master-stall", "the firmware stalls 45 ms mid-move; the drives hold; reset, enable",
     master_stall},
};

}  // namespace

std::span<const Scenario> scenarios() { return kScenarios; }

const Scenario* find_scenario(std::string_view name) {
  for (const Scenario& s : kScenarios)
    if (s.name == name) return &s;
  return nullptr;
}

}  // namespace hip::sim::runner
