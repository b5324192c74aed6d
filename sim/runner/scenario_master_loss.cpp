// sim/runner/scenario_master_loss.cpp: see scenario_master_loss.hpp.
#include "sim/runner/scenario_master_loss.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "firmware/canopen/cia402.hpp"
#include "sim/runner/fault_scenario.hpp"
#include "sim/runner/telemetry_log.hpp"

namespace hip::sim::runner {
namespace {
constexpr double kRadToDeg = 57.295779513082320876798154814105;
// The move interrupted: large enough to be at speed when the master goes silent.
const Eigen::Vector3d kMoveTarget(0.2, -0.15, 0.1);

// Every period's true pose, the stalled ones included (LockstepRunner::on_cycle skips those).
class PoseTrace {
 public:
  explicit PoseTrace(LockstepRunner& r) : r_(r) {}
  // Starts measuring excursions from the pose now.
  void mark() {
    ref_ = r_.plant().q();
    max_deg_ = 0;
  }
  double max_deg() const { return max_deg_; }
  void sample() {
    max_deg_ = std::max(max_deg_, orientation_error(ref_, r_.plant().q()) * kRadToDeg);
  }

 private:
  LockstepRunner& r_;
  Eigen::Vector3d ref_ = Eigen::Vector3d::Zero();
  double max_deg_ = 0;
};

// Bring-up, then the move, `into_move_s` into it; returns the platform's speed there (deg/s).
double start_move(LockstepRunner& r, const MasterLossOptions& m) {
  r.bring_up();
  r.run(200);
  r.host().command(control::CommandType::kMoveTo, kMoveTarget);
  r.run_until([&] { return r.node().controller().mode() == control::Mode::kMoving; }, 5000,
              "the move starting");
  const int into = static_cast<int>(std::lround(m.into_move_s * 1e3));
  r.run(into - 1);
  const Eigen::Vector3d before = r.plant().q();
  r.cycle();
  return orientation_error(before, r.plant().q()) * kRadToDeg / 1e-3;
}

bool all_in_quick_stop(LockstepRunner& r) {
  bool all = true;
  for (int i = 0; i < 3; ++i)
    all = all && r.drive(i).state() == canopen::cia402::State::kQuickStopActive;
  return all;
}

// After the silence the cycles run through LockstepRunner (run_until, recover_by_commands): the
// traces sample in its per-cycle hook, beside the scenario watch's (the faults latched).
void hook(LockstepRunner& r, PoseTrace& whole, PoseTrace& takeover) {
  r.on_cycle = [watch = r.on_cycle, &whole, &takeover](LockstepRunner& x) {
    if (watch) watch(x);
    whole.sample();
    takeover.sample();
  };
}
}  // namespace

MasterLossResult run_master_kill(const LockstepOptions& o, const MasterLossOptions& m) {
  LockstepRunner r(o);
  ScenarioWatch watch(r);
  MasterLossResult out;
  out.scenario.name = "master-kill";
  PoseTrace whole(r), takeover(r);
  out.speed_at_silence_deg_s = start_move(r, m);
  watch.arm();
  whole.mark();
  const Eigen::Vector3d at_silence = r.plant().q();
  out.scenario.fault_s = static_cast<double>(r.now()) * 1e-9;
  const int silent = static_cast<int>(std::lround(m.silent_s * 1e3));
  const int window = static_cast<int>(std::lround(m.hold_window_s * 1e3));
  r.stall_firmware(silent + 1);  // the firmware never runs again; restart_firmware replaces it
  for (int k = 0; k < silent - window; ++k) {
    r.cycle();
    whole.sample();
  }
  // The window: excursions from where the joint came to rest, judged at the end of the silence.
  std::vector<Eigen::Vector3d> poses;
  poses.reserve(static_cast<std::size_t>(window));
  for (int k = 0; k < window; ++k) {
    r.cycle();
    whole.sample();
    poses.push_back(r.plant().q());
  }
  const Eigen::Vector3d rest = r.plant().q();
  for (const auto& q : poses)
    out.hold_wander_deg = std::max(out.hold_wander_deg, orientation_error(rest, q) * kRadToDeg);
  out.rest_offset_deg = orientation_error(at_silence, rest) * kRadToDeg;
  out.held_in_quick_stop = all_in_quick_stop(r);
  std::string found;
  for (int i = 0; i < 3; ++i)
    found += fmt::format("{}{}", i ? ", " : "", canopen::cia402::state_name(r.drive(i).state()));

  takeover.mark();
  hook(r, whole, takeover);
  r.restart_firmware();
  r.run_until(
      [&] {
        const auto md = r.node().controller().mode();
        return md == control::Mode::kReady || md == control::Mode::kFault;
      },
      6000, "the restarted firmware taking over the held drives");
  const double taken_s = static_cast<double>(r.now()) * 1e-9 - out.scenario.fault_s - m.silent_s;
  recover_by_commands(r, out.scenario);
  watch.finish(out.scenario);  // the faults; the drift is the traces', the silent periods included
  out.takeover_drift_deg = takeover.max_deg();
  out.scenario.pose_drift_deg = whole.max_deg();
  out.scenario.note = fmt::format(
      "silent {:.1f} s from {:.1f} deg/s into the move; the drives held in: {}; the new firmware "
      "took them over in {:.3f} s; rest {:.3f} deg from the silence pose, wander {:.4f} deg over "
      "the last {:.1f} s, take-over drift {:.4f} deg",
      m.silent_s, out.speed_at_silence_deg_s, found, taken_s, out.rest_offset_deg,
      out.hold_wander_deg, m.hold_window_s, out.takeover_drift_deg);
  return out;
}

MasterLossResult run_master_stall(const LockstepOptions& o, const MasterLossOptions& m) {
  LockstepRunner r(o);
  ScenarioWatch watch(r);
  MasterLossResult out;
  out.scenario.name = "master-stall";
  PoseTrace whole(r), takeover(r);
  out.speed_at_silence_deg_s = start_move(r, m);
  watch.arm();
  whole.mark();
  out.scenario.fault_s = static_cast<double>(r.now()) * 1e-9;
  r.stall_firmware(m.stall_cycles);
  for (int k = 0; k < m.stall_cycles; ++k) {
    r.cycle();
    whole.sample();
  }
  takeover.mark();
  hook(r, whole, takeover);
  r.run(1000);  // the firmware runs on: its reaction to the stall, and the hold
  out.held_in_quick_stop = all_in_quick_stop(r);
  std::string found;
  for (int i = 0; i < 3; ++i)
    found += fmt::format("{}{}", i ? ", " : "", canopen::cia402::state_name(r.drive(i).state()));
  recover_by_commands(r, out.scenario);
  watch.finish(out.scenario);  // the faults; the drift is the traces', the silent periods included
  out.takeover_drift_deg = takeover.max_deg();
  out.scenario.pose_drift_deg = whole.max_deg();
  out.scenario.note = fmt::format(
      "stalled {} ms at {:.1f} deg/s into the move; 1 s later the drives were in: {}; drift after "
      "the stall {:.4f} deg",
      m.stall_cycles, out.speed_at_silence_deg_s, found, out.takeover_drift_deg);
  return out;
}

}  // namespace hip::sim::runner
