// sim/plant/friction.hpp: the friction torque of one motor shaft (brushes, bearings, coupling),
// viscous plus Coulomb, on the motor side.
//
// Model choice: smooth Coulomb friction, c * tanh(omega / omega_s), not stick-slip. A true
// stick-slip model switches between "stuck" (a constraint) and "sliding" (a force) and needs event
// localisation in the integrator; that would break the plant's fixed 0.1 ms exchange with the
// drives and its bit-for-bit determinism. The regularisation speed omega_s keeps the stiffness
// low enough for the integrator: the plant sets it per link (PlantOptions, 0.1 rad/s there, N times
// that at the motor), so the link-side stiffness N c / omega_s_link against the ~1e-2 kg m^2 link
// inertia gives time constants of 20 ms and more. The price: below ~omega_s the shaft creeps under
// a torque smaller than c instead of sticking. Zero speed gives exactly zero friction, so a pose
// held still sees only gravity (the statics test relies on it).
#pragma once

#include <cmath>

namespace hip::sim {

struct ShaftFriction {
  double viscous = 0.0;          // N m s/rad
  double coulomb = 0.0;          // N m
  double smoothing_speed = 0.1;  // rad/s at this shaft, omega_s of the tanh
};

// Friction torque opposing the motion, N m (positive for positive speed: subtract it).
inline double friction_torque(const ShaftFriction& f, double omega) {
  double t = f.viscous * omega;
  if (f.coulomb != 0.0) t += f.coulomb * std::tanh(omega / f.smoothing_speed);
  return t;
}

}  // namespace hip::sim
