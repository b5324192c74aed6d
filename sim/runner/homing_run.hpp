// sim/runner/homing_run.hpp: the lockstep rig of an uncalibrated machine (issue: bring-up):
// the plant powers up at a pose drawn from a seed, with its stops and the encoders' index
// channels (sim/plant), encoder counts zero there, and the firmware is not told the offsets, so
// it must home (firmware/app/homing_sequence.hpp) before it can move. And the homing's figures:
// how far the zero it found is from the true one, in encoder counts, and how long it took.
#pragma once

#include <array>
#include <cstdint>

#include "firmware/model/homing_parameters.hpp"
#include "sim/runner/lockstep_runner.hpp"

namespace hip::sim::runner {

// The start pose for `seed`: proximal angles uniform in the stop box shrunk by `margin` rad on
// every side (away from the stops), the platform pose their forward kinematics gives.
Eigen::Vector3d unknown_start_pose(std::uint64_t seed, const model::HomingParameters<double>& h,
                                   double margin = 0.15);

// Makes `o` the uncalibrated machine starting at unknown_start_pose(seed): q0, the plant's stops
// and index angles from `h`, encoder offsets so that each counter reads 0 at the start, and
// offsets_unknown with `h` for the firmware.
void use_unknown_start(LockstepOptions& o, std::uint64_t seed,
                       const model::HomingParameters<double>& h);

struct HomingFigures {
  // Per axis: the zero offset homing found minus the true one (counts at theta = 0 in the
  // drive's counter), and the largest magnitude of the three.
  std::array<std::int64_t, 3> error_counts{};
  std::int64_t home_error_counts = 0;
  double homing_time_s = 0;  // from the home command's start of the sequence to its end
};

// After a successful LockstepRunner::home().
HomingFigures homing_figures(LockstepRunner& runner);

}  // namespace hip::sim::runner
