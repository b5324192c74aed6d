// firmware/model/homing_parameters.hpp: the mechanical stops of the three proximal links and how
// the drives home against them: the [stops] and [homing] tables of the parameter file
// (params_toml.hpp: parse_homing_parameters), separate from Parameters because only the bring-up
// (firmware/app/homing_sequence.hpp) and the plant's stop model (sim/plant) read them.
//
// Stops (link side, rad, per proximal pin): lower[i] < theta_i < upper[i]. The defaults, +-0.7 rad
// on every chain, are chosen so that the whole box of joint angles they leave is free of
// singularities (tests/model: HomingParameters.StopBoxIsSingularityFree samples it: every corner
// and grid point has a forward-kinematics solution with a margin above the controller's
// singularity threshold) and the paper trajectory (|theta| <= 0.56 rad) never touches them.
//
// Index: the encoder's index pulse sits at motor angle index_angle[i] + k 2 pi (motor side, rad,
// from theta = 0). Where it is on a given rig is measured once (home with method 37 on a fixture
// at theta = 0, then read where the index homing lands) and written here.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>

namespace hip::model {

template <typename S>
struct StopParameters {
  std::array<S, 3> lower{S(-0.7), S(-0.7), S(-0.7)};  // rad, link side
  std::array<S, 3> upper{S(0.7), S(0.7), S(0.7)};     // rad, link side
  S stiffness = S(2000);  // N m/rad at the link: contact spring (plant only)
  S damping = S(2);       // N m s/rad at the link: contact damper, while pressed in (plant only)
};

template <typename S>
struct HomingParameters {
  StopParameters<S> stops{};
  // EPOS4 homing method (6098): -1 current threshold positive + index (the default: the stop
  // finds the turn, the index the count), -2 negative + index, -3 / -4 without index (the stop
  // alone: its contact and the threshold set the count), 37 actual position (a fixture holds
  // theta = 0).
  int method = -1;
  S switch_speed = S(0.3);  // rad/s, link side: towards the stop (6099:01)
  S zero_speed = S(0.05);   // rad/s, link side: towards the index (6099:02)
  S acceleration = S(2.0);  // rad/s^2, link side (609A)
  // A (30B2): the stop is "reached" at this current. Above the largest static load a moving chain
  // meets in the stop box (gravity of the paper's bodies: up to 0.29 N m, 9.7 A, on chain 1), below
  // the 15 A output current limit.
  S current_threshold = S(12.0);
  S axis_timeout = S(20);  // s per axis, from its start to homing attained
  // The trip point (where the current reached the threshold) must lie within this of the stop
  // the parameters name, else the threshold tripped early (a load, not the stop) or late.
  S stop_tolerance = S(0.05);  // rad, link side
  // Motor angle of the index pulse at theta = 0 + k 2 pi (see the header), rad, motor side.
  std::array<S, 3> index_angle{S(0.35), S(0.45), S(0.55)};
};

// The link angle of the reference a method homes on, for axis i with gear ratio N: the stop
// itself (-3 / -4), the first index below the upper stop (-1) or above the lower stop (-2),
// theta = 0 for 37. Index methods 33 / 34 are not used on the mechanism (no stop bounds the
// search) and give NaN.
template <typename S>
S homing_reference_angle(const HomingParameters<S>& h, int axis, S gear_ratio) {
  const auto i = static_cast<std::size_t>(axis);
  const S two_pi = S(6.283185307179586);
  const S phi = h.index_angle[i];
  switch (h.method) {
    case -1:
      return (phi + std::floor((gear_ratio * h.stops.upper[i] - phi) / two_pi) * two_pi) /
             gear_ratio;
    case -2:
      return (phi + std::ceil((gear_ratio * h.stops.lower[i] - phi) / two_pi) * two_pi) /
             gear_ratio;
    case -3:
      return h.stops.upper[i];
    case -4:
      return h.stops.lower[i];
    case 37:
      return S(0);
    default:
      return std::numeric_limits<S>::quiet_NaN();
  }
}

}  // namespace hip::model
