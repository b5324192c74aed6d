// sim/runner/fault_scenario.hpp: one row of the fault-reaction policy run in lockstep
// (`hip-sim --lockstep --scenario NAME [--params FILE] --json`): a fault is injected into the
// closed loop (firmware node, bus, drives, plant with gravity), the controller reacts, and the
// joint is brought back by host commands only. The figures every scenario reports:
//   pose_drift_deg  the largest orientation error between the plant's true pose and its pose at
//                   the fault, from the fault until the joint is held again (the end of the run,
//                   which comes after the re-enable and a settling time);
//   recovered       the run ends with the controller enabled and holding, no fault latched,
//                   every drive in Operation enabled, reached by host commands only;
//   faults          the names of the faults the controller latched, in order of first latch.
// The bookkeeping of the bus-level rows (drive reboot, master restart: scenario_reboot.cpp), which
// run on LockstepOptions of their own; their rows are in the one table, scenarios.cpp.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sim/runner/lockstep_runner.hpp"
#include "sim/runner/scenarios.hpp"

namespace hip::sim::runner {

// The scenarios' shared bookkeeping, hooked into LockstepRunner::on_cycle: the drift from the
// pose at arm() and the faults latched by whichever node runs (a restarted one included).
class ScenarioWatch {
 public:
  explicit ScenarioWatch(LockstepRunner& r);
  void arm();  // the fault happens now: drift is measured from here
  void finish(ScenarioResult& out) const;
  double fault_s() const { return fault_s_; }

 private:
  void sample();
  LockstepRunner& r_;
  bool armed_ = false;
  Eigen::Vector3d q_fault_ = Eigen::Vector3d::Zero();
  double drift_deg_ = 0, fault_s_ = 0;
  std::vector<std::string> faults_;
};

// Brings the controller back by host commands only: reset while in fault, then enable, then
// `settle_cycles` of holding. Fills recovered and recovered_s; a step that does not happen in
// time ends it with recovered false and the reason in note.
void recover_by_commands(LockstepRunner& r, ScenarioResult& out, int settle_cycles = 500);

ScenarioResult run_drive_reboot(const LockstepOptions& o);
ScenarioResult run_master_restart(const LockstepOptions& o);

}  // namespace hip::sim::runner
