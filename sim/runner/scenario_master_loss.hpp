// sim/runner/scenario_master_loss.hpp: the master lost in the middle of a motion, in lockstep
// with gravity. The drives hold the joint by themselves: their heartbeat consumer (1016) times
// out and runs the abort-connection reaction (6007 = 3, the Quick stop command), which with
// 605A = 6 ramps to rest at 6085 and stays in Quick stop active, the drive's own velocity loop
// holding zero speed on its own encoder through the motor model and the plant
// (docs/epos4-facts.md section 4, firmware/canopen/drive_config.hpp).
//   master-kill   the firmware dies mid-move (no frame from it again), stays dead for
//                 `silent_s`, then a new firmware starts, takes the held drives over
//                 (canopen_master.cpp: found in Quick stop active, kept there) and the user
//                 enables (transition 16: the drives' power never goes off).
//   master-stall  the firmware stalls mid-move for `stall_cycles` periods (a loaded host) and
//                 runs on; the joint is held whichever side of the drives' consumer timeout the
//                 stall ends on; the user resets and enables.
// The figures, each an orientation error of the plant's true pose, sampled every period
// (the silent ones included):
//   rest_offset_deg      the pose at the end of the silence against the pose when it began
//   hold_wander_deg      the largest excursion from the pose at the end of the silence over its
//                        last `hold_window_s` (the joint stays where it came to rest)
//   takeover_drift_deg   the largest excursion from the pose at the restart (the stall's end)
//                        until the end of the run: the new master's take-over and enable
//   pose_drift_deg       (in scenario) the largest excursion from the pose at the silence's
//                        start, over the whole run
#pragma once

#include "sim/runner/lockstep_runner.hpp"
#include "sim/runner/scenarios.hpp"

namespace hip::sim::runner {

struct MasterLossOptions {
  double silent_s = 3.0;       // master-kill: how long no firmware runs
  double hold_window_s = 2.0;  // the end of the silence over which the hold is judged
  int stall_cycles = 45;       // master-stall: the stall, in periods
  double into_move_s = 0.3;    // the silence starts this long after the move began
};

struct MasterLossResult {
  ScenarioResult scenario;
  double speed_at_silence_deg_s = 0;  // the platform's angular speed when the master went silent
  double rest_offset_deg = 0;
  double hold_wander_deg = 0;
  double takeover_drift_deg = 0;
  bool held_in_quick_stop = false;  // every drive in Quick stop active at the end of the silence
};

MasterLossResult run_master_kill(const LockstepOptions& o, const MasterLossOptions& m = {});
MasterLossResult run_master_stall(const LockstepOptions& o, const MasterLossOptions& m = {});

}  // namespace hip::sim::runner
