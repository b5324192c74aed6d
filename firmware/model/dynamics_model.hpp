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
//   proximal i: W = N_i e_i^T (N_i the signed motor axis). The link's frame [e_i, P_i, e_i x P_i]
//               (body_frames.hpp) has N_i = sigma_i e_i as its first axis (sigma = motor_turn_sign
//               = +1, +1, -1), so in the spin frame [N_i, P_i, N_i x P_i] (the body frame for
//               chains 1, 2; turned by pi about P_3 for chain 3, which negates x and z) tau_i is
//               the first component of the moment: Ixx thetaddot_i - ((m c') x g')_x, with c' =
//               (sigma c_x, c_y, sigma c_z) the centre of mass in that frame and g' = (., P_i . g,
//               (N_i x P_i) . g) (the gyroscopic term has no component along the spin axis, and
//               Ixx, the inertia about the axis line, is the same in both frames);
//   distal i:   W = P_i P_i^T W_p + N_i e_i^T: tau_i gains N_i . moment and P_i (P_i . moment) is
//               passed on to the platform;
//   platform and payload share the frame R(q) and are one body here; W_p = -M^-1 A, so
//               tau += -A M^-T (platform moment + what the distal links passed on), one solve.
// The result equals dynamics.hpp's body-by-body sum up to rounding (tests/model compares them).
// Written by hand: the mechanism's own structure; a general multibody library cannot use it.
#pragma once

#include <array>
#include <cstddef>

#include "firmware/model/body_frames.hpp"
#include "firmware/model/body_motion.hpp"
#include "firmware/model/jacobian.hpp"
#include "firmware/model/kinematics.hpp"
#include "firmware/model/mass_properties.hpp"
#include "firmware/model/parameters.hpp"

namespace hip::model {

// The constants of one parameter set that the cycle needs, each in its body's own frame.
template <typename S>
struct DynamicsModel {
  std::array<S, 3> proximal_ixx{};          // kg m^2, (I about O)_xx: the inertia about N_i
  std::array<Vec3<S>, 3> proximal_mc{};     // kg m, m c' in the spin frame [N_i, P_i, N_i x P_i]
  std::array<Mat3<S>, 3> distal_inertia{};  // kg m^2, about O
  std::array<Vec3<S>, 3> distal_mc{};
  Mat3<S> platform_inertia = Mat3<S>::Zero();  // platform + payload, about O, frame R(q)
  Vec3<S> platform_mc = Vec3<S>::Zero();
  Vec3<S> gravity = Vec3<S>::Zero();  // m/s^2, base frame
  std::array<Drive<S>, 3> drive{};
};

// I_com + m (|c|^2 1 - c c^T) (mass_properties.hpp's inertia_about_origin) written out: the
// Parameters overloads build a DynamicsModel on every call, so this is on their cycle path.
template <typename S>
Mat3<S> inertia_about_o(const RigidBody<S>& b) {
  const Vec3<S>& c = b.com;
  const S m = b.mass;
  const S xx = c(0) * c(0), yy = c(1) * c(1), zz = c(2) * c(2);
  const S xy = m * c(0) * c(1), xz = m * c(0) * c(2), yz = m * c(1) * c(2);
  Mat3<S> i = b.inertia;
  i(0, 0) += m * (yy + zz);
  i(1, 1) += m * (xx + zz);
  i(2, 2) += m * (xx + yy);
  i(0, 1) -= xy;
  i(1, 0) -= xy;
  i(0, 2) -= xz;
  i(2, 0) -= xz;
  i(1, 2) -= yz;
  i(2, 1) -= yz;
  return i;
}

template <typename S>
DynamicsModel<S> make_dynamics_model(const Parameters<S>& p) {
  DynamicsModel<S> d;
  for (std::size_t i = 0; i < 3; ++i) {
    const RigidBody<S>& pr = p.proximal[i];
    d.proximal_ixx[i] =
        pr.inertia(0, 0) + pr.mass * (pr.com(1) * pr.com(1) + pr.com(2) * pr.com(2));
    const S sigma = motor_turn_sign<S>(static_cast<int>(i));
    d.proximal_mc[i] = pr.mass * Vec3<S>(sigma * pr.com(0), pr.com(1), sigma * pr.com(2));
    d.distal_inertia[i] = inertia_about_o(p.distal[i]);
    d.distal_mc[i] = p.distal[i].mass * p.distal[i].com;
  }
  d.platform_inertia = inertia_about_o(p.platform) + inertia_about_o(p.payload);
  d.platform_mc = p.platform.mass * p.platform.com + p.payload.mass * p.payload.com;
  d.gravity = p.gravity;
  d.drive = p.drive;
  return d;
}

// Small 3-vector helpers written out per component: on fixed-size 3-vectors they compile to
// straight-line code (Eigen's packet paths for size 3 cost about twice the instructions here).
template <typename S>
S dot3(const Vec3<S>& a, const Vec3<S>& b) {
  return a(0) * b(0) + a(1) * b(1) + a(2) * b(2);
}

template <typename S>
Vec3<S> cross3(const Vec3<S>& a, const Vec3<S>& b) {
  return Vec3<S>(a(1) * b(2) - a(2) * b(1), a(2) * b(0) - a(0) * b(2), a(0) * b(1) - a(1) * b(0));
}

template <typename S>
Vec3<S> mul3(const Mat3<S>& m, const Vec3<S>& v) {
  return Vec3<S>(m(0, 0) * v(0) + m(0, 1) * v(1) + m(0, 2) * v(2),
                 m(1, 0) * v(0) + m(1, 1) * v(1) + m(1, 2) * v(2),
                 m(2, 0) * v(0) + m(2, 1) * v(1) + m(2, 2) * v(2));
}

// m^T v.
template <typename S>
Vec3<S> mul3t(const Mat3<S>& m, const Vec3<S>& v) {
  return Vec3<S>(m(0, 0) * v(0) + m(1, 0) * v(1) + m(2, 0) * v(2),
                 m(0, 1) * v(0) + m(1, 1) * v(1) + m(2, 1) * v(2),
                 m(0, 2) * v(0) + m(1, 2) * v(1) + m(2, 2) * v(2));
}

// I w' + w x I w - (m c) x g': Euler's equation about O in the body frame.
template <typename S>
[[gnu::always_inline]] inline Vec3<S> body_frame_moment(const Mat3<S>& inertia, const Vec3<S>& mc,
                                                        const Vec3<S>& w, const Vec3<S>& wdot,
                                                        const Vec3<S>& g) {
  const Vec3<S> iw = mul3(inertia, w);
  const Vec3<S> iwd = mul3(inertia, wdot);
  const Vec3<S> gyro = cross3(w, iw);
  const Vec3<S> grav = cross3(mc, g);
  return Vec3<S>(iwd(0) + gyro(0) - grav(0), iwd(1) + gyro(1) - grav(1),
                 iwd(2) + gyro(2) - grav(2));
}

// One chain's axes and rates at the current state, as the body-frame sum uses them (on f = 0).
template <typename S>
struct ChainState {
  Vec3<S> p, s;  // P_i, S_i, base frame
  Vec3<S> np;    // N_i x P_i = dP_i/dtheta_i, the third axis of the proximal link's spin frame
  Vec3<S> m;     // S_i x P_i, row i of M; the distal link's third axis is P_i x S_i = -m
  S a;           // A_ii = (N_i x P_i) . S_i
  S sn;          // S_i . N_i
  S thetadot, thetaddot;
  S phidot;  // P_i . omega_p: the distal link's spin about P_i relative to the proximal
};

template <typename S>
using ChainStates = std::array<ChainState<S>, 3>;

// The body-frame sum given the chains, R(q), M^-1 and the platform's angular velocity and
// acceleration (base frame), which the fused evaluation already has as E qdot and
// E qddot + Edot qdot.
template <typename S>
Vec3<S> link_torques_on_loop(const DynamicsModel<S>& d, const ChainStates<S>& c, const Mat3<S>& r,
                             const Mat3<S>& m_inv, const Vec3<S>& omega_p,
                             const Vec3<S>& omegadot_p) {
  // Platform and payload, frame R(q).
  const Vec3<S> gp = mul3t(r, d.gravity);
  const Vec3<S> mp = body_frame_moment<S>(d.platform_inertia, d.platform_mc, mul3t(r, omega_p),
                                          mul3t(r, omegadot_p), gp);
  Vec3<S> platform_side = mul3(r, mp);
  // S_i . g = s_i . (R^T g) with s_1 = e_y, s_2 = e_z, s_3 = -e_x (eq. 5).
  const S s_dot_g[3] = {gp(1), gp(2), -gp(0)};
  Vec3<S> tau;
  for (int i = 0; i < 3; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const ChainState<S>& ch = c[k];
    const Vec3<S>& p = ch.p;
    const Vec3<S>& np = ch.np;
    // Proximal link in its spin frame [N, P, N x P]: only the first component of its moment
    // reaches tau_i.
    const Vec3<S>& mc = d.proximal_mc[k];
    const S gy = dot3(p, d.gravity), gz = dot3(np, d.gravity);
    tau(i) = d.proximal_ixx[k] * ch.thetaddot - (mc(1) * gz - mc(2) * gy);

    // Distal link, frame [P, S, U = P x S]. On f = 0 (P.S = 0, P.N = 0, |P| = 1, and
    // U.N = S.(N x P) = A_ii, U.(N x P) = -S.N) its angular velocity and acceleration in its own
    // frame reduce to w = (phidot, thetadot_i S.N, thetadot_i A_ii) and
    // w' = (P.omegadot_d, thetaddot_i S.N + thetadot_i phidot A_ii,
    //       thetaddot_i A_ii - thetadot_i phidot S.N), with phidot = P.omega_p; and of its moment
    // R_d m, N . R_d m = S.N m_1 + A_ii m_2 reaches tau_i and P (P . R_d m) = P m_0 the platform.
    const S td = ch.thetadot, tdd = ch.thetaddot, a = ch.a, sn = ch.sn, phidot = ch.phidot;
    const S pdd = td * dot3(np, omega_p) + dot3(p, omegadot_p);
    const Vec3<S> w(phidot, td * sn, td * a);
    const Vec3<S> wd(pdd, tdd * sn + td * phidot * a, tdd * a - td * phidot * sn);
    const Vec3<S> gb(gy, s_dot_g[k], -dot3(ch.m, d.gravity));
    const Vec3<S> mb = body_frame_moment<S>(d.distal_inertia[k], d.distal_mc[k], w, wd, gb);
    tau(i) += sn * mb(1) + a * mb(2);
    platform_side(0) += p(0) * mb(0);
    platform_side(1) += p(1) * mb(0);
    platform_side(2) += p(2) * mb(0);
  }
  // W_p^T x = -A M^-T x.
  const Vec3<S> y = mul3t(m_inv, platform_side);
  return Vec3<S>(tau(0) - c[0].a * y(0), tau(1) - c[1].a * y(1), tau(2) - c[2].a * y(2));
}

// The chains as link_torques_on_loop takes them, from evaluated constraint gradients.
template <typename S>
ChainStates<S> chain_states_from(const ConstraintGradients<S>& g, const Vec3<S>& thetadot,
                                 const Vec3<S>& thetaddot, const Vec3<S>& omega_p) {
  ChainStates<S> c;
  for (int i = 0; i < 3; ++i) {
    ChainState<S>& ch = c[static_cast<std::size_t>(i)];
    const Vec3<S> n = g.n.col(i);
    ch.p = g.p.col(i);
    ch.s = g.s.col(i);
    ch.np = cross3(n, ch.p);
    ch.m = g.m.row(i).transpose();
    ch.a = g.a_diag(i);
    ch.sn = dot3(ch.s, n);
    ch.thetadot = thetadot(i);
    ch.thetaddot = thetaddot(i);
    ch.phidot = dot3(ch.p, omega_p);
  }
  return c;
}

// Rigid-body torque dual to theta (link side), from gradients g evaluated at (theta, q) on f = 0.
template <typename S>
Vec3<S> link_torques_from(const DynamicsModel<S>& d, const ConstraintGradients<S>& g,
                          const Vec3<S>& thetadot, const Vec3<S>& thetaddot) {
  const Mat3<S> m_inv = g.m.inverse();
  const Vec3<S> omega_p = -(m_inv * g.a_diag.cwiseProduct(thetadot));
  const Vec3<S> h = constraint_accel_bias(g, thetadot, omega_p);
  const Vec3<S> omegadot_p = -(m_inv * (g.a_diag.cwiseProduct(thetaddot) + h));
  return link_torques_on_loop(d, chain_states_from(g, thetadot, thetaddot, omega_p), g.r, m_inv,
                              omega_p, omegadot_p);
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
    tau_motor(i) =
        load + d.rotor_inertia * d.gear_ratio * thetaddot(i) + d.viscous * motor_speed + coulomb;
  }
  return tau_motor;
}

}  // namespace hip::model
