// sim/plant/pin_stop.hpp: the mechanical stops of the three proximal links: a one-sided, stiff,
// damped contact on each proximal pin, active only beyond the stop angle (homing drives the links
// against them; firmware/model/homing_parameters.hpp places them).
//
// Model: torque -(k d + c thetadot) for a penetration d beyond the stop, clipped so that the
// contact pushes the link out and never pulls it in (a stop cannot hold a link that leaves it).
// The spring is stiff against the motor's torque (2000 N m/rad by default: 12 A through the RE 40
// presses it in by 1.8e-4 rad, an eighth of an encoder count) and soft enough for the mechanism's
// fixed 1 ms step (with chain 1's ~7e-3 kg m^2 its natural frequency, ~500 rad/s, is far below
// the RK4 step's stability bound of 2.8 / 1 ms). Away from the stops the torque is exactly zero, so
// runs that never reach them are bit-identical with and without the stops. C++17-clean: included by
// the Simbody files.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>

namespace hip::sim {

struct PinStops {
  bool enabled = false;
  std::array<double, 3> lower{}, upper{};  // rad, link side
  double stiffness = 0.0;                  // N m/rad
  double damping = 0.0;                    // N m s/rad
};

// The stop's torque on proximal pin i at link angle theta and rate theta_dot, N m at the link.
inline double stop_torque(const PinStops& s, std::size_t i, double theta, double theta_dot) {
  if (!s.enabled) return 0.0;
  if (theta > s.upper[i])
    return std::min(0.0, -(s.stiffness * (theta - s.upper[i]) + s.damping * theta_dot));
  if (theta < s.lower[i])
    return std::max(0.0, -(s.stiffness * (theta - s.lower[i]) + s.damping * theta_dot));
  return 0.0;
}

}  // namespace hip::sim
