// tests/plant/plant_reference.hpp: what the plant is checked against, computed in the tests
// themselves: an exact minimal-coordinate integration of firmware/model's dynamics (classical RK4
// on (theta, thetadot) with q from Newton forward kinematics at every stage), and the paper's
// eq. 36 trajectory with its exact motor-side rates and accelerations.
#pragma once

#include <Eigen/Cholesky>
#include <cmath>
#include <numbers>

#include "firmware/model/dynamics.hpp"
#include "firmware/model/jacobian.hpp"
#include "firmware/model/kinematics.hpp"

namespace hip::sim::test {

using Vec3 = Eigen::Vector3d;

// Rigid mechanism with reflected rotors, link-side torques tau_link(t, theta, thetadot).
struct ReferenceState {
  Vec3 theta = Vec3::Zero();
  Vec3 theta_dot = Vec3::Zero();
  Vec3 q = Vec3::Zero();  // kept as the Newton guess for the next evaluation
};

template <typename Torque>
Vec3 reference_accel(const model::Parameters<double>& p, const Vec3& theta, const Vec3& theta_dot,
                     Vec3& q_guess, const Torque& tau_link, double t) {
  const model::FkResult<double> fk = model::forward_kinematics(theta, q_guess);
  q_guess = fk.q;
  const Eigen::Matrix3d m = model::mass_matrix_with_rotors(p, theta, fk.q);
  const Vec3 rhs = tau_link(t, theta, theta_dot) - model::bias_torques(p, theta, fk.q, theta_dot);
  return m.llt().solve(rhs);
}

// One classical RK4 step of length h from time t.
template <typename Torque>
void reference_step(const model::Parameters<double>& p, ReferenceState& s, double t, double h,
                    const Torque& tau) {
  Vec3 g = s.q;
  const Vec3 k1v = reference_accel(p, s.theta, s.theta_dot, g, tau, t);
  const Vec3 k1x = s.theta_dot;
  const Vec3 k2x = s.theta_dot + 0.5 * h * k1v;
  const Vec3 k2v = reference_accel(p, s.theta + 0.5 * h * k1x, k2x, g, tau, t + 0.5 * h);
  const Vec3 k3x = s.theta_dot + 0.5 * h * k2v;
  const Vec3 k3v = reference_accel(p, s.theta + 0.5 * h * k2x, k3x, g, tau, t + 0.5 * h);
  const Vec3 k4x = s.theta_dot + h * k3v;
  const Vec3 k4v = reference_accel(p, s.theta + h * k3x, k4x, g, tau, t + h);
  s.theta += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
  s.theta_dot += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
  s.q = model::forward_kinematics(s.theta, g).q;
}

// Paper eq. 36: alpha = -sin(2t + pi)/2, beta = sin(2t + pi/2)/2, gamma = -sin(2t + pi)/2.
struct TrajectorySample {
  Vec3 q, qdot, qddot;
  Vec3 theta, theta_dot, theta_ddot;
};

inline TrajectorySample paper_trajectory(double t) {
  const double pi = std::numbers::pi;
  const double a = 2.0 * t + pi, b = 2.0 * t + pi / 2.0;
  TrajectorySample s;
  s.q = Vec3(-std::sin(a) / 2.0, std::sin(b) / 2.0, -std::sin(a) / 2.0);
  s.qdot = Vec3(-std::cos(a), std::cos(b), -std::cos(a));
  s.qddot = Vec3(2.0 * std::sin(a), -2.0 * std::sin(b), 2.0 * std::sin(a));
  s.theta = model::inverse_kinematics(s.q).theta;
  s.theta_dot = model::theta_rate(s.theta, s.q, s.qdot);
  s.theta_ddot = model::theta_accel(s.theta, s.q, s.qdot, s.qddot);
  return s;
}

// Parameters for the comparisons: the model has Coulomb friction as sign(), the plant as a smooth
// tanh; both are switched off where the rigid-body dynamics is what is being compared.
inline model::Parameters<double> without_friction(model::Parameters<double> p) {
  for (auto& d : p.drive) d.viscous = d.coulomb = 0.0;
  return p;
}

}  // namespace hip::sim::test
