// host_tools/hipctl/rig_run_alignment.hpp: from the captures of `hipctl identify --bus`
// (identify_rig.hpp) to the recording the fit takes: the capture put on the controller's cycle
// grid, the excitation found in it by its planned motor angles, and two runs aligned with each
// other. Pure functions of the captured data, so they are tested without a bus
// (tests/host_tools/test_rig_run_alignment.cpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "sim/identify/excitation.hpp"
#include "sim/identify/recording.hpp"

namespace hip::tools {

using identify::Vec3d;

// One run's capture: per sample the measured motor angles, its torque(s) and its cycle's start.
struct RigRun {
  std::vector<Vec3d> theta;  // rad
  std::vector<double> tau;   // the probed motor's actual torque, N m (NaN: not measured)
  std::vector<Vec3d> tau3;   // the three commanded motor torques, N m
  std::vector<double> t;     // s, each sample's cycle start since the first's
  std::size_t filled = 0;    // cycles filled (missed by the controller, or without the torque)
};

inline constexpr std::int64_t kMaxFilledCycles = 10;  // a longer gap is a stalled run
inline constexpr double kPlanAgree = 5e-3;  // rad RMS (the tracking error is hundredths of a deg)
inline constexpr int kMaxShift = 1000;      // cycles: how far two runs' starts may differ

// The capture on the controller's 1 ms cycle grid. A controller process that missed ticks (a late
// wake-up on a loaded host) records nothing for them, and its next sample starts late: each
// sample's cycle is its start rounded to the period, and the cycles between two samples are
// filled, the angles linearly and the torques held (the drives held the last command meanwhile:
// that is the torque the motors gave); `filled` counts them. A gap of more than kMaxFilledCycles
// is a stalled run: Failure.
RigRun on_cycle_grid(const RigRun& run, std::size_t& filled);

// The excitation's planned motor angles (inverse kinematics of its platform angles), one per
// 1 ms cycle over `periods` periods. Failure if it leaves the kinematics' reach.
std::vector<Vec3d> planned_theta(const identify::Excitation& e, int periods);

// Where the excitation starts in theta (one per cycle): the stretch nearest the plan's angles.
// Failure if even that one differs by more than kPlanAgree RMS; rms receives it.
std::size_t excitation_start(const std::vector<Vec3d>& theta, const std::vector<Vec3d>& plan,
                             double& rms);

// The recording: n cycles of theta and tau from `at`, stamped 1 ms apart.
void keep_excitation(const std::vector<Vec3d>& theta, const std::vector<Vec3d>& tau, std::size_t at,
                     std::size_t n, identify::Recording& r);

// The shift d (cycles, |d| <= kMaxShift) with run b's sample i + d nearest run a's sample i, over
// an overlap of more than half of a.
int align(const RigRun& a, const RigRun& b);

}  // namespace hip::tools
