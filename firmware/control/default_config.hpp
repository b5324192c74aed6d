// firmware/control/default_config.hpp: a controller configuration derived from the model's
// parameters, so the gains follow the mechanism (payload, gearhead) instead of being magic
// numbers. The derivation (each motor's loop a second-order system on its own diagonal of the
// joint-side mass matrix at the home pose, kp = m w^2 / (n eta), kd = 2 zeta m w / (n eta),
// ki = kp w / 8) is model/gain_bounds.hpp's bandwidth_gains, which also gives the host's range
// checks. A parameter set with tuned gains ([gains], Parameters::gains.given) gets those instead,
// and its feedforward switch (default_controller_config with an explicit bandwidth, as hip-sim
// --bandwidth and the gain limits ask, always derives).
// The rate estimate's bandwidth (derivative_cutoff_hz: the motion observer's poles,
// motion_observer.hpp) is 6 x the loop bandwidth: the observer sits inside the loop, and in the
// lockstep paper run below 4 x the loop rings (at 2.5 x it limit-cycles), while above 6 x the
// encoder's count steps reach the torque with no gain in tracking (4 x tracks visibly worse, 8 x
// no better with a larger maximum). The torque limit is what the drive's current limit allows,
// I_max k_t. Bandwidth 8 Hz, damping 0.9 by default: with the encoder's 1.53 mrad count at 1:1,
// higher gains turn quantisation into torque noise faster than they reduce the error the
// feedforward leaves, and lower ones leave more of a model error (the plant masses +20 % run
// tracks about twice as badly at 6 Hz). (Lockstep runs with the pose paired at the SYNC's
// arrival, lockstep_runner.hpp; the figures are in the README.)
#pragma once

#include <cmath>
#include <numbers>

#include "firmware/control/controller_io.hpp"
#include "firmware/model/dynamics.hpp"
#include "firmware/model/gain_bounds.hpp"
#include "firmware/model/kinematics.hpp"

namespace hip::control {

template <typename S>
ControllerConfig<S> default_controller_config(const model::Parameters<S>& p, S bandwidth_hz,
                                              S damping = S(model::kDefaultDamping)) {
  ControllerConfig<S> c;
  c.parameters = p;
  const auto derived = model::bandwidth_gains(p, bandwidth_hz, damping);
  const S w = S(2) * std::numbers::pi_v<S> * bandwidth_hz;
  for (std::size_t i = 0; i < 3; ++i) {
    PidGains<S>& g = c.gains[i];
    g.kp = derived[i].kp;
    g.kd = derived[i].kd;
    g.ki = derived[i].ki;
    g.derivative_cutoff_hz = derived[i].derivative_cutoff_hz;
    g.tracking_time = S(1) / w;
  }
  c.torque_limit = p.current_limit * p.motor.torque_constant;
  for (auto& g : c.gains) g.integral_limit = S(0.25) * c.torque_limit;
  c.supervisor.current_limit =
      S(1.1) * p.current_limit;  // the drive clips at 1.0: above is a fault
  return c;
}

// The configuration the rig's parameters ask for: their tuned gains if they have them, else the
// default bandwidth's.
template <typename S>
ControllerConfig<S> default_controller_config(const model::Parameters<S>& p) {
  ControllerConfig<S> c = default_controller_config(p, S(model::kDefaultBandwidthHz));
  if (!p.gains.given) return c;
  for (std::size_t i = 0; i < 3; ++i) {
    const model::AxisGains<S>& t = p.gains.axis[i];
    c.gains[i].kp = t.kp;
    c.gains[i].ki = t.ki;
    c.gains[i].kd = t.kd;
    c.gains[i].derivative_cutoff_hz = t.derivative_cutoff_hz;
  }
  c.feedforward = p.gains.feedforward;
  return c;
}

}  // namespace hip::control
