// tests/common/eq2_reference.hpp: an independent statement of the mechanism's rigid-body inverse
// dynamics that reads the body frames off the paper literally, to check that firmware/model, the
// Simbody plant and the MuJoCo model all read a parameter set as the same mass distribution.
//
//   frames    proximal i: [N_i, P_i, N_i x P_i] with N_i the columns of eq. 2 (the identity, so
//             N_3 = +e_z); distal i: [P_i, S_i, P_i x S_i]; platform and payload: R(q) of eq. 4.
//   axes      P_i(theta) of eq. 1, S_i = R s_i of eq. 3 and 5, theta_i from eq. 6 (P_i . S_i = 0)
//             on the branch through theta = 0 at q = 0.
//   hinges    the proximal link turns about a_i = P_i x dP_i/dtheta_i, the axis eq. 1 turns P_i
//             about (P_i is a unit vector normal to it), whatever its sign; the distal link about
//             P_i relative to it, the platform about S_i relative to the distal link.
//   motion    omega_p = E qdot, omegadot_p = E qddot + Edot qdot (E's columns are the axes of
//             eq. 4's three turns); along chain i, omega_p = thetadot a + phidot P + psidot S,
//             solved for the three hinge rates, and differentiated once with Pdot = thetadot a x P,
//             Sdot = omega_p x S for the hinge accelerations.
//   torques   virtual work: every body's moment about O, I_O omegadot + omega x I_O omega -
//             (R c) x m g, projected through delta omega_b = L_b delta omega_p onto the platform,
//             and from there onto theta by the chains' map thetadot = K omega_p: tau = K^-T sum
//             L_b^T M_b.
// It shares nothing with firmware/model but the Parameters struct.
#pragma once

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "firmware/model/parameters.hpp"
#include "tests/common/box_body.hpp"

namespace hip::test {

struct Eq2Solution {
  Eigen::Vector3d theta, thetadot, thetaddot;
  Eigen::Vector3d tau;                   // N m, link side, dual to theta
  std::array<Eigen::Matrix3d, 8> frame;  // proximal 1-3, distal 1-3, platform, payload
};

inline Eigen::Matrix3d eq2_frame(const Eigen::Vector3d& u, const Eigen::Vector3d& v) {
  Eigen::Matrix3d r;
  r << u, v, u.cross(v);
  return r;
}

// Eq. 1: the columns P_i(theta) and their derivatives dP_i/dtheta_i.
inline Eigen::Matrix3d eq1_p(const Eigen::Vector3d& t) {
  Eigen::Matrix3d p;
  p << 0, std::cos(t(1)), -std::sin(t(2)),  //
      -std::sin(t(0)), 0, -std::cos(t(2)),  //
      std::cos(t(0)), -std::sin(t(1)), 0;
  return p;
}

inline Eigen::Matrix3d eq1_dp(const Eigen::Vector3d& t) {
  Eigen::Matrix3d p;
  p << 0, -std::sin(t(1)), -std::cos(t(2)),  //
      -std::cos(t(0)), 0, std::sin(t(2)),    //
      -std::sin(t(0)), -std::cos(t(1)), 0;
  return p;
}

inline Eq2Solution eq2_inverse_dynamics(const model::Parameters<double>& par,
                                        const Eigen::Vector3d& q, const Eigen::Vector3d& qdot,
                                        const Eigen::Vector3d& qddot) {
  using Eigen::Matrix3d;
  using Eigen::Vector3d;
  const Matrix3d n_eq2 = Matrix3d::Identity();  // eq. 2
  const Vector3d ez = Vector3d::UnitZ(), ey = Vector3d::UnitY(), ex = Vector3d::UnitX();
  const Eigen::AngleAxisd rz(q(0), ez), ry(q(1), ey), rx(q(2), ex);
  const Matrix3d r = (rz * ry * rx).toRotationMatrix();  // eq. 4
  Matrix3d s_local;
  s_local << ey, ez, -ex;  // eq. 5's s_i
  const Matrix3d s = r * s_local;

  Eq2Solution out;
  // Eq. 6 solved for theta_i: P_1.S_1 = -s1 S1y + c1 S1z, P_2.S_2 = c2 S2x - s2 S2z,
  // P_3.S_3 = -s3 S3x - c3 S3y.
  out.theta = Vector3d(std::atan2(s(2, 0), s(1, 0)), std::atan2(s(0, 1), s(2, 1)),
                       std::atan2(s(1, 2), -s(0, 2)));
  const Matrix3d p = eq1_p(out.theta), dp = eq1_dp(out.theta);

  Matrix3d e;
  e << ez, rz * ey, (rz * ry) * ex;
  Matrix3d edot = Matrix3d::Zero();
  edot.col(1) = (qdot(0) * ez).cross(e.col(1));
  edot.col(2) = (qdot(0) * ez + qdot(1) * e.col(1)).cross(e.col(2));
  const Vector3d omega_p = e * qdot;
  const Vector3d omegadot_p = e * qddot + edot * qdot;

  std::array<Vector3d, 8> omega, omegadot;
  std::array<Matrix3d, 8> l;  // delta omega_b = L_b delta omega_p
  Matrix3d k;                 // thetadot = K omega_p
  for (int i = 0; i < 3; ++i) {
    const Vector3d pi = p.col(i), si = s.col(i);
    const Vector3d a = pi.cross(dp.col(i));
    Matrix3d hinges;
    hinges << a, pi, si;
    const Matrix3d c = hinges.inverse();
    const Vector3d rates = c * omega_p;
    const Vector3d pdot = rates(0) * a.cross(pi), sdot = omega_p.cross(si);
    const Vector3d acc = c * (omegadot_p - rates(1) * pdot - rates(2) * sdot);
    out.thetadot(i) = rates(0);
    out.thetaddot(i) = acc(0);
    k.row(i) = c.row(0);
    omega[i] = rates(0) * a;
    omegadot[i] = acc(0) * a;
    omega[3 + i] = rates(0) * a + rates(1) * pi;
    omegadot[3 + i] = acc(0) * a + acc(1) * pi + rates(1) * pdot;
    l[i] = a * c.row(0);
    l[3 + i] = a * c.row(0) + pi * c.row(1);
    out.frame[i] = eq2_frame(n_eq2.col(i), pi);
    out.frame[3 + i] = eq2_frame(pi, si);
  }
  for (int b = 6; b < 8; ++b) {
    omega[b] = omega_p;
    omegadot[b] = omegadot_p;
    l[b] = Matrix3d::Identity();
    out.frame[b] = r;
  }

  const std::array<const model::RigidBody<double>*, 8> bodies{
      &par.proximal[0], &par.proximal[1], &par.proximal[2], &par.distal[0],
      &par.distal[1],   &par.distal[2],   &par.platform,    &par.payload};
  Vector3d platform_force = Vector3d::Zero();
  for (int b = 0; b < 8; ++b) {
    const model::RigidBody<double>& body = *bodies[b];
    const Matrix3d& rb = out.frame[b];
    const Vector3d c = rb * body.com;
    const Matrix3d i_o = rb * body.inertia * rb.transpose() +
                         body.mass * (c.squaredNorm() * Matrix3d::Identity() - c * c.transpose());
    const Vector3d moment =
        i_o * omegadot[b] + omega[b].cross(i_o * omega[b]) - c.cross(body.mass * par.gravity);
    platform_force += l[b].transpose() * moment;
  }
  out.tau = k.transpose().inverse() * platform_force;
  return out;
}

// Every body with a centre of mass off its frame's plane and a component along each frame axis,
// a full inertia tensor, a payload off the platform's axes, and gravity tilted 30 degrees off -z
// (a hip whose trunk leans: horizontal components in both x and y). Drives are ideal (ratio 1,
// no rotor, no loss, no friction), so link torque and motor torque are the same.
inline model::Parameters<double> eq2_check_parameters() {
  using Eigen::Vector3d;
  model::Parameters<double> p;
  for (int i = 0; i < 3; ++i) {
    const double k = 1.0 + 0.13 * i;
    p.proximal[i] =
        box_body(0.12 * k, Vector3d(0.035 * k, 0.062, 0.021 * k), Vector3d(0.05, 0.11 * k, 0.02),
                 Vector3d(0.7, -0.4 * k, 1.0), 0.5 + 0.2 * i);
    p.distal[i] =
        box_body(0.16 / k, Vector3d(0.071, 0.094 / k, -0.027 * k), Vector3d(0.09 * k, 0.15, 0.025),
                 Vector3d(-0.3, 1.0, 0.6 * k), 0.9 - 0.15 * i);
  }
  p.platform = box_body(0.35, Vector3d(0.014, -0.019, 0.026), Vector3d(0.30, 0.25, 0.06),
                        Vector3d(0.4, -0.2, 1.0), 0.6);
  p.payload = box_body(0.4, Vector3d(-0.011, 0.017, -0.08), Vector3d(0.06, 0.07, 0.2),
                       Vector3d(1.0, 0.5, 0.3), 0.35);
  const double tilt = 30.0 * 3.14159265358979323846 / 180.0;
  p.gravity = 9.81 * Vector3d(std::sin(tilt) * 0.6, -std::sin(tilt) * 0.8, -std::cos(tilt));
  return p;
}

// Random platform states inside the workspace, the same sequence in every test that uses them.
struct Eq2State {
  Eigen::Vector3d q, qdot, qddot;
};

inline std::vector<Eq2State> eq2_random_states(int n) {
  std::mt19937_64 rng(20261217);
  std::uniform_real_distribution<double> pose(-0.7, 0.7), rate(-3.0, 3.0), accel(-15.0, 15.0);
  std::vector<Eq2State> out;
  for (int k = 0; k < n; ++k) {
    out.push_back({Eigen::Vector3d(pose(rng), pose(rng), pose(rng)),
                   Eigen::Vector3d(rate(rng), rate(rng), rate(rng)),
                   Eigen::Vector3d(accel(rng), accel(rng), accel(rng))});
  }
  return out;
}

// The largest torque and the largest differences of an engine's torques from the reference's and
// from firmware/model's, over the states added.
struct Eq2Agreement {
  double peak = 0.0, to_reference = 0.0, to_model = 0.0;
  void add(const Eigen::Vector3d& reference, const Eigen::Vector3d& engine,
           const Eigen::Vector3d& model) {
    peak = std::max(peak, reference.cwiseAbs().maxCoeff());
    to_reference = std::max(to_reference, (engine - reference).cwiseAbs().maxCoeff());
    to_model = std::max(to_model, (engine - model).cwiseAbs().maxCoeff());
  }
};

}  // namespace hip::test
