// sim/identify/recording.hpp: from a recording (every cycle's time, measured link angles and
// the drives' actual motor torques) to the fit's samples: angles, rates and accelerations by a
// Savitzky-Golay filter (a cubic fitted by least squares over 2 M + 1 samples around each one,
// differentiated), and the torques through the same filter, so that both are delayed alike
// (not at all: the window is centred; the recording is processed after the run). The encoder's
// count steps are what limits the accelerations: a wider window averages more of them but bends
// the faster harmonics, so the excitation stays slow against the window (excitation.hpp).
#pragma once

#include <string>
#include <vector>

#include "sim/identify/fit.hpp"

namespace hip::identify {

struct Recording {
  std::vector<double> t;     // s, strictly increasing, evenly spaced (every cycle, no gaps)
  std::vector<Vec3d> theta;  // rad, link side
  std::vector<Vec3d> tau;    // N m, motor shaft
};

struct FilterOptions {
  int half_window = 30;  // M: samples each side
  int decimate = 5;      // keep every k-th filtered sample
};

// Throws std::invalid_argument naming the problem: sizes differ, too short for the window, time
// not increasing, a gap (a step more than 1.5 x the median), or a pose the forward kinematics
// cannot close.
std::vector<Sample> prepare_samples(const Recording& r, const FilterOptions& o = FilterOptions{});

}  // namespace hip::identify
