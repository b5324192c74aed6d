// firmware/control/default_config.hpp: a controller configuration derived from the model's
// parameters, so the gains follow the mechanism (payload, gearhead) instead of being magic
// numbers. Each motor's loop is treated as a second-order system on its own diagonal of the
// joint-side mass matrix (rigid links plus reflected rotor inertia) at the home pose; the
// computed-torque feedforward removes the coupling and gravity, so the PID only has to place
// the error dynamics:
//   kp = m w^2 / (n eta),  kd = 2 zeta m w / (n eta),  ki = kp w / 8     (w = 2 pi f_bw)
// (the 1/(n eta) turns joint-side torque into motor-shaft torque, the unit the drive takes).
// The rate estimate's bandwidth (derivative_cutoff_hz: the motion observer's poles,
// motion_observer.hpp) is 6 x the loop bandwidth: the observer sits inside the loop, and in the
// lockstep paper run below 4 x the loop rings (at 2.5 x it limit-cycles), while above 6 x the
// encoder's count steps reach the torque with little gain in tracking (0.0173 deg RMS at 4 x,
// 0.0100 at 6 x, 0.0100 at 8 x with a larger maximum). The torque limit is what the drive's
// current limit allows, I_max k_t. Bandwidth 8 Hz, damping 0.9 by default: with the encoder's
// 1.53 mrad count at 1:1, higher gains turn quantisation into torque noise faster than they reduce
// the error the feedforward leaves (10 Hz: 0.0125 deg RMS), and lower ones leave more of a model
// error (6 Hz: plant masses +20 % give 0.087 deg RMS against 0.039 at 8 Hz). (Lockstep figures
// with the pose paired at the SYNC's arrival, lockstep_runner.hpp.)
#pragma once

#include <cmath>
#include <numbers>

#include "firmware/control/controller_io.hpp"
#include "firmware/model/dynamics.hpp"
#include "firmware/model/kinematics.hpp"

namespace hip::control {

template <typename S>
ControllerConfig<S> default_controller_config(const model::Parameters<S>& p, S bandwidth_hz = S(8),
                                              S damping = S(0.9)) {
  ControllerConfig<S> c;
  c.parameters = p;
  const Vec3<S> home = Vec3<S>::Zero();
  const model::Mat3<S> m =
      model::mass_matrix_with_rotors(p, model::inverse_kinematics(home).theta, home);
  const S w = S(2) * std::numbers::pi_v<S> * bandwidth_hz;
  for (int i = 0; i < 3; ++i) {
    const auto& d = p.drive[static_cast<std::size_t>(i)];
    const S to_motor = S(1) / (d.gear_ratio * d.gear_efficiency);
    PidGains<S>& g = c.gains[static_cast<std::size_t>(i)];
    g.kp = m(i, i) * w * w * to_motor;
    g.kd = S(2) * damping * m(i, i) * w * to_motor;
    g.ki = g.kp * w / S(8);
    g.derivative_cutoff_hz = S(6) * bandwidth_hz;
    g.tracking_time = S(1) / w;
  }
  c.torque_limit = p.current_limit * p.motor.torque_constant;
  for (auto& g : c.gains) g.integral_limit = S(0.25) * c.torque_limit;
  c.supervisor.current_limit =
      S(1.1) * p.current_limit;  // the drive clips at 1.0: above is a fault
  return c;
}

}  // namespace hip::control
