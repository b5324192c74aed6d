// firmware/model/gain_bounds.hpp: the PID gains a parameter set implies, and the range a tuned
// gain must lie in, both from the mechanism (its inertia and its gravity load), so that the
// defaults, the host protocol's range checks and the stored [gains] table use one derivation.
//
// Bandwidth gains (the control core's defaults, control/default_config.hpp). Each motor's loop is
// a second-order system on its own diagonal m of the joint-side mass matrix (rigid links plus
// reflected rotor inertia) at the home pose; the computed-torque feedforward removes coupling and
// gravity, so the PID only places the error dynamics m e'' + kd e' + kp e = 0:
//   kp = m w^2 / (n eta),  kd = 2 zeta m w / (n eta),  ki = kp w / 8,  cutoff = 6 f_bw
// (w = 2 pi f_bw; 1/(n eta) turns joint-side torque into motor-shaft torque, the drive's unit).
// The step response of that loop: rise time (10-90 %) about (1 - 0.4167 zeta + 2.917 zeta^2) / w,
// settling (2 %) about 4 / (zeta w); ki adds a slow pole-zero pair that the step shows as a tail.
//
// Upper bounds: the gains of kMaxGainBandwidthHz at damping kMaxGainDamping on each axis's own
// inertia. Beyond that the 1 kHz loop with its 1.5-period torque delay has no phase margin left.
// Derivative cutoff within [kMinDerivativeCutoffHz, kMaxDerivativeCutoffHz] (below Nyquist).
//
// Lower bound on kp (the holding gain): a kp that cannot hold the joint is refused in every mode,
// not only while enabled, because it takes effect at the next enable. The proportional term alone
// must hold the rig's largest static gravity torque on the motor, G_i, with an error of at most
// kHoldErrorRad at the motor: kp_min_i = G_i / kHoldErrorRad. That is the case the feedforward
// does not cover: the feedforward switched off (allowed), or the model's gravity wrong by the
// whole load, and the integral not yet built up (it starts from zero at every enable, ki may be
// 0, and its limit is a quarter of the torque limit). G_i is the largest |gravity torque| of motor
// i at rest over a 5 x 5 x 5 grid of Table 1's workspace (poses where the inverse dynamics is
// defined), with the rig's payload. Evaluated in float on every port (host and MCU alike give the
// same bound for the same record; the grid is cheap enough for the MCU's boot and record commit).
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <numbers>

#include "firmware/model/dynamics.hpp"
#include "firmware/model/inverse_dynamics.hpp"
#include "firmware/model/kinematics.hpp"
#include "firmware/model/parameters.hpp"
#include "firmware/model/workspace.hpp"

namespace hip::model {

inline constexpr double kDefaultBandwidthHz = 8.0;
inline constexpr double kDefaultDamping = 0.9;
inline constexpr double kCutoffPerBandwidth = 6.0;
inline constexpr double kMaxGainBandwidthHz = 50.0;
inline constexpr double kMaxGainDamping = 2.0;
inline constexpr double kMinDerivativeCutoffHz = 1.0;
inline constexpr double kMaxDerivativeCutoffHz = 400.0;  // below the 500 Hz Nyquist limit
inline constexpr double kHoldErrorRad = 0.05;            // P alone holds gravity within this
inline constexpr int kHoldGridPoints = 5;                // per platform axis

template <typename S>
std::array<AxisGains<S>, 3> bandwidth_gains(const Parameters<S>& p,
                                            S bandwidth_hz = S(kDefaultBandwidthHz),
                                            S damping = S(kDefaultDamping)) {
  const Vec3<S> home = Vec3<S>::Zero();
  const Mat3<S> m = mass_matrix_with_rotors(p, inverse_kinematics(home).theta, home);
  const S w = S(2) * std::numbers::pi_v<S> * bandwidth_hz;
  std::array<AxisGains<S>, 3> out{};
  for (int i = 0; i < 3; ++i) {
    const auto& d = p.drive[static_cast<std::size_t>(i)];
    const S to_motor = S(1) / (d.gear_ratio * d.gear_efficiency);
    AxisGains<S>& g = out[static_cast<std::size_t>(i)];
    g.kp = m(i, i) * w * w * to_motor;
    g.kd = S(2) * damping * m(i, i) * w * to_motor;
    g.ki = g.kp * w / S(8);
    g.derivative_cutoff_hz = S(kCutoffPerBandwidth) * bandwidth_hz;
  }
  return out;
}

// The largest static gravity torque on each motor (N m, motor shaft) over the workspace grid.
template <typename S>
std::array<S, 3> peak_gravity_torque(const Parameters<S>& p) {
  const DynamicsModel<S> dyn = make_dynamics_model(p);
  const WorkspaceLimits<S> w{};
  const S lo[3] = {w.alpha_min, w.beta_min, w.gamma_min},
          hi[3] = {w.alpha_max, w.beta_max, w.gamma_max};
  std::array<S, 3> peak{};
  const Vec3<S> rest = Vec3<S>::Zero();
  constexpr int n = kHoldGridPoints;
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b)
      for (int c = 0; c < n; ++c) {
        const int k[3] = {a, b, c};
        Vec3<S> q;
        for (int j = 0; j < 3; ++j) q(j) = lo[j] + (hi[j] - lo[j]) * S(k[j]) / S(n - 1);
        const auto id = inverse_dynamics(dyn, q, rest, rest);
        if (id.status != KinStatus::kOk || !id.tau_motor.allFinite()) continue;
        for (int j = 0; j < 3; ++j) {
          const S t = std::abs(id.tau_motor(j));
          if (t > peak[static_cast<std::size_t>(j)]) peak[static_cast<std::size_t>(j)] = t;
        }
      }
  return peak;
}

// The range of each tuned gain (motor-shaft units; see the header).
struct GainBounds {
  std::array<double, 3> kp_min{}, kp_max{}, ki_max{}, kd_max{};
  std::array<double, 3> peak_gravity{};  // N m, the G_i of kp_min
  double cutoff_min_hz = kMinDerivativeCutoffHz;
  double cutoff_max_hz = kMaxDerivativeCutoffHz;
};

inline GainBounds gain_bounds(const Parameters<double>& p) {
  const Parameters<float> pf = cast_parameters<float>(p);
  const auto hi = bandwidth_gains<float>(pf, float(kMaxGainBandwidthHz), float(kMaxGainDamping));
  const std::array<float, 3> g = peak_gravity_torque<float>(pf);
  GainBounds b;
  for (std::size_t i = 0; i < 3; ++i) {
    b.peak_gravity[i] = static_cast<double>(g[i]);
    b.kp_min[i] = static_cast<double>(g[i] / float(kHoldErrorRad));
    b.kp_max[i] = static_cast<double>(hi[i].kp);
    b.ki_max[i] = static_cast<double>(hi[i].ki);
    b.kd_max[i] = static_cast<double>(hi[i].kd);
  }
  return b;
}

}  // namespace hip::model
