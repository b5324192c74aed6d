// firmware/model/dynamics_model.hpp: the per-cycle form of the rigid-body inverse dynamics of
// dynamics.hpp (Euler's equation about O for every body, projected by virtual work), written in
// each body's own frame so that nothing is rotated into the base frame but vectors.
//
// dynamics.hpp states, for body b with orientation R_b, inertia about O in its own frame I_b and
// first mass moment m_b c_b,
//   moment_b = R_b I_b R_b^T omegadot + omega x (R_b I_b R_b^T omega) - (R_b m c) x g.
// Since R_b is a rotation, R_b (u x v) = (R_b u) x (R_b v), so the same moment is
//   moment_b = R_b (I_b w' + w x I_b w - (m c) x g'),  w = R_b^T omega, w' = R_b^T omegadot,
//                                                     g' = R_b^T g,
// three matrix-vector products instead of two matrix-matrix products per body, and I_b, m c are
// constants of the parameter set: DynamicsModel holds them, built once at start-up.
// The projection tau = sum_b W_b^T moment_b uses the structure of W_b (body_motion.hpp):
//   proximal i: W = N_i e_i^T, and N_i is the first axis of its frame, so tau_i gains the first
//               component of the body-frame moment: Ixx thetaddot_i - ((m c) x g')_x (the
//               gyroscopic term has no component along the spin axis);
//   distal i:   W = P_i P_i^T W_p + N_i e_i^T: tau_i gains N_i . moment and P_i (P_i . moment) is
//               passed on to the platform;
//   platform and payload share the frame R(q) and are one body here; W_p = -M^-1 A, so
//               tau += -A M^-T (platform moment + what the distal links passed on), one solve.
// The result equals dynamics.hpp's body-by-body sum up to rounding (tests/model compares them).
// Written by hand: the mechanism's own structure; a general multibody library cannot use it.
#pragma once

#include <array>
#include <cstddef>

#include "firmware/model/jacobian.hpp"
#include "firmware/model/kinematics.hpp"
#include "firmware/model/mass_properties.hpp"
#include "firmware/model/parameters.hpp"

namespace hip::model {

// The constants of one parameter set that the cycle needs, each in its body's own frame.
template <typename S>
struct DynamicsModel {
  std::array<S, 3> proximal_ixx{};         // kg m^2, (I about O)_xx: the inertia about N_i
  std::array<Vec3<S>, 3> proximal_mc{};    // kg m, m c
  std::array<Mat3<S>, 3> distal_inertia{};  // kg m^2, about O
  std::array<Vec3<S>, 3> distal_mc{};
  Mat3<S> platform_inertia = Mat3<S>::Zero();  // platform + payload, about O, frame R(q)
  Vec3<S> platform_mc = Vec3<S>::Zero();
  Vec3<S> gravity = Vec3<S>::Zero();           // m/s^2, base frame
  std::array<Drive<S>, 3> drive{};
};

template <typename S>
DynamicsModel<S> make_dynamics_model(const Parameters<S>& p) {
  DynamicsModel<S> d;
  for (std::size_t i = 0; i < 3; ++i) {
    d.proximal_ixx[i] = inertia_about_origin(p.proximal[i])(0, 0);
    d.proximal_mc[i] = p.proximal[i].mass * p.proximal[i].com;
    d.distal_inertia[i] = inertia_about_origin(p.distal[i]);
    d.distal_mc[i] = p.distal[i].mass * p.distal[i].com;
  }
  d.platform_inertia = inertia_about_origin(p.platform) + inertia_about_origin(p.payload);
  d.platform_mc = p.platform.mass * p.platform.com + p.payload.mass * p.payload.com;
  d.gravity = p.gravity;
  d.drive = p.drive;
  return d;
}

// I w' + w x I w - (m c) x g': Euler's equation about O in the body frame.
template <typename S>
Vec3<S> body_frame_moment(const Mat3<S>& inertia, const Vec3<S>& mc, const Vec3<S>& w,
                          const Vec3<S>& wdot, const Vec3<S>& g) {
  return inertia * wdot + w.cross(inertia * w) - mc.cross(g);
}

// Rigid-body torque dual to theta (link side), from gradients g evaluated at (theta, q) on f = 0.
template <typename S>
Vec3<S> link_torques_from(const DynamicsModel<S>& d, const ConstraintGradients<S>& g,
                          const Vec3<S>& thetadot, const Vec3<S>& thetaddot) {
  const Mat3<S> m_inv = g.m.inverse();
  const Vec3<S> omega_p = -(m_inv * g.a_diag.cwiseProduct(thetadot));
  const Vec3<S> h = constraint_accel_bias(g, thetadot, omega_p);
  const Vec3<S> omegadot_p = -(m_inv * (g.a_diag.cwiseProduct(thetaddot) + h));

  // Platform and payload, frame R(q).
  const Mat3<S> rt = g.r.transpose();
  Vec3<S> platform_side =
      g.r * body_frame_moment<S>(d.platform_inertia, d.platform_mc, rt * omega_p,
                                 rt * omegadot_p, rt * d.gravity);
  Vec3<S> tau;
  for (int i = 0; i < 3; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const Vec3<S> n = g.n.col(i), p = g.p.col(i), s = g.s.col(i);
    const Vec3<S> np = n.cross(p);
    // Proximal link, frame [N, P, N x P]: only the first component of its moment reaches tau_i.
    const Vec3<S>& mc = d.proximal_mc[k];
    const S gy = p.dot(d.gravity), gz = np.dot(d.gravity);
    tau(i) = d.proximal_ixx[k] * thetaddot(i) - (mc(1) * gz - mc(2) * gy);

    // Distal link, frame [P, S, P x S].
    Mat3<S> rd;
    rd.col(0) = p;
    rd.col(1) = s;
    rd.col(2) = p.cross(s);
    const S phidot = p.dot(omega_p);
    const Vec3<S> pdot = thetadot(i) * np;
    const Vec3<S> omega_d = thetadot(i) * n + p * phidot;
    const Vec3<S> omegadot_d =
        thetaddot(i) * n + pdot * phidot + p * (pdot.dot(omega_p) + p.dot(omegadot_p));
    const Mat3<S> rdt = rd.transpose();
    const Vec3<S> moment =
        rd * body_frame_moment<S>(d.distal_inertia[k], d.distal_mc[k], rdt * omega_d,
                                  rdt * omegadot_d, rdt * d.gravity);
    tau(i) += n.dot(moment);
    platform_side += p * p.dot(moment);
  }
  // W_p^T x = -A M^-T x.
  tau -= g.a_diag.cwiseProduct(m_inv.transpose() * platform_side);
  return tau;
}

// Motor shaft torque (motor side, N m) that delivers tau_link at the link, per drive: see
// motor_torques_for in dynamics.hpp.
template <typename S>
Vec3<S> motor_torques_for_drives(const std::array<Drive<S>, 3>& drive, const Vec3<S>& tau_link,
                                 const Vec3<S>& thetadot, const Vec3<S>& thetaddot) {
  Vec3<S> tau_motor;
  for (int i = 0; i < 3; ++i) {
    const Drive<S>& d = drive[static_cast<std::size_t>(i)];
    const bool motoring = tau_link(i) * thetadot(i) >= S(0);
    const S load = motoring ? tau_link(i) / (d.gear_ratio * d.gear_efficiency)
                            : tau_link(i) * d.gear_efficiency / d.gear_ratio;
    const S motor_speed = d.gear_ratio * thetadot(i);
    const S coulomb = motor_speed > S(0) ? d.coulomb : (motor_speed < S(0) ? -d.coulomb : S(0));
    tau_motor(i) = load + d.rotor_inertia * d.gear_ratio * thetaddot(i) + d.viscous * motor_speed +
                   coulomb;
  }
  return tau_motor;
}

}  // namespace hip::model
