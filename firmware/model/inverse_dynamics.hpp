// firmware/model/inverse_dynamics.hpp: the fused per-cycle evaluation of everything the
// computed-torque feedforward needs from one desired state (q, qdot, qddot): the inverse
// kinematics (eq. 1-6), A, B and J (eq. 7-8), the motor rates and accelerations, and the link and
// motor torques (dynamics.hpp, in the body frames of dynamics_model.hpp). It gives the numbers of
// the separate calls (inverse_kinematics, jacobians, theta_rate, theta_accel, motor_torques) up to
// rounding; tests/model compares them. What makes it cheaper than those calls:
//   - sin/cos of alpha, beta, gamma once (EulerTrig); R from them; S_i are columns of R.
//   - theta_i by atan2 of S_i's components (c_i, s_i) in the plane normal to N_i (inverse
//     kinematics), theta_3 = -alpha without atan2 (home_branch_theta), and P_i of eq. 1 from the
//     same components normalized: (cos theta_i, sin theta_i) = (c_i, s_i) / h_i, h_i = |(c_i,
//     s_i)|, so no sin/cos of theta. For chain 3, (c_3, s_3) = cos(beta) (cos alpha, -sin alpha):
//     h_3 = |cos beta| and P_3 = sign(cos beta) (sin alpha, -cos alpha, 0), no square root.
//   - These P_i are P_i = sigma_i (N_i x S_i) / h_i with sigma = (+1, +1, -1) (eq. 1's signs), so
//       A_ii = (N_i x P_i) . S_i = -P_i . (N_i x S_i) = -sigma_i h_i:  A = diag(-h_1, -h_2, h_3),
//     which is also the singularity measure of the inverse kinematics (a_margin = min h_i), and
//     the rows of M are m_i = S_i x P_i = sigma_i (N_i - (S_i . N_i) S_i) / h_i (S_i a unit
//     vector): a few products each instead of a cross product, likewise N_i x P_i.
//   - M^-1 by the cross products of M's rows m_0, m_1, m_2 (M^-1 = [m_1 x m_2, m_2 x m_0, m_0 x
//   m_1]
//     / det M,
//     with det M = m_0 . (m_1 x m_2), whose magnitude is b_margin), B = M E and
//     J = -B^-1 A = -E^-1 (M^-1 A) from E's columns (e_z, Rz(alpha) e_y, R e_x) and E^-1 in closed
//     form (rotation.hpp: det E = -cos beta).
//   - The second-derivative bias of f (jacobian.hpp) on f = 0 simplifies: with P.S = 0,
//       h_i = 2 thetadot_i (N x P).(omega x S) + P.(omega x (omega x S))
//           = (P.omega) (S.omega - 2 thetadot_i N.S),
//     by (a x b).(c x d) = (a.c)(b.d) - (a.d)(b.c) and omega x (omega x S) = omega (omega.S) -
//     S |omega|^2; P.omega is also the distal link's spin phidot that the dynamics needs.
// Written by hand: the mechanism's own closed forms; no library has them.
#pragma once

#include <cmath>
#include <cstdint>

#include "firmware/model/dynamics_model.hpp"
#include "firmware/model/jacobian.hpp"
#include "firmware/model/kinematics.hpp"
#include "firmware/model/parameters.hpp"
#include "firmware/model/rotation.hpp"

namespace hip::model {

// Everything the computed-torque feedforward needs from one desired pose. status is the inverse
// kinematics' (kSingular also when a margin is below singular_threshold<S>(), where the rates are
// undefined; the fields after theta are then not filled in).
template <typename S>
struct InverseDynamics {
  KinStatus status = KinStatus::kOk;
  Vec3<S> theta = Vec3<S>::Zero(), thetadot = Vec3<S>::Zero(), thetaddot = Vec3<S>::Zero();
  Jacobians<S> jac{};
  Vec3<S> tau_link = Vec3<S>::Zero();   // N m, dual to theta
  Vec3<S> tau_motor = Vec3<S>::Zero();  // N m at the motor shafts
};

// Which fields an evaluation fills in besides the rates and the margins (always); the others
// keep their defaults (zero). Each part is computed the same way whichever others are asked for,
// so the numbers do not depend on it. The controller's desired state needs theta and the rates
// (the torques too without a lead sample), its feedforward's lead sample only the torques.
struct IdParts {
  bool theta = true;      // the home branch's theta (two atan2)
  bool torques = true;    // tau_link, tau_motor (and M^-1 for them)
  bool jacobians = true;  // J, A, B
};

template <typename S>
InverseDynamics<S> inverse_dynamics(const DynamicsModel<S>& d, const Vec3<S>& q,
                                    const Vec3<S>& qdot, const Vec3<S>& qddot,
                                    IdParts parts = IdParts{}) {
  using std::abs;
  using std::sqrt;
  InverseDynamics<S> out;
  if (!all_finite(q)) {
    out.status = KinStatus::kOutOfReach;
    return out;
  }
  const EulerTrig<S> tr = euler_trig(q);
  const Mat3<S> r = rotation(tr);
  if (parts.theta) out.theta = home_branch_theta(r, q(0), tr.cb);

  // Inverse kinematics' components: S_1 = R e_y -> (S1y, S1z), S_2 = R e_z -> (S2z, S2x).
  const S c1 = r(1, 1), s1 = r(2, 1);
  const S c2 = r(2, 2), s2 = r(0, 2);
  const S h1 = sqrt(c1 * c1 + s1 * s1), h2 = sqrt(c2 * c2 + s2 * s2), h3 = abs(tr.cb);
  const S t = singular_threshold<S>();
  if (!(h1 >= t) || !(h2 >= t) || !(h3 >= t)) {
    out.status = KinStatus::kSingular;
    return out;
  }
  const S k1 = S(1) / h1, k2 = S(1) / h2;
  const S sec_b = S(1) / tr.cb;
  const S sigma3 = tr.cb > S(0) ? S(1) : S(-1);

  // Per chain (u_i, v_i) = (cos theta_i, sin theta_i) = (c_i, s_i) / h_i; P_i as printed in eq. 1,
  // N_i x P_i, and m_i = S_i x P_i in the closed forms of the header comment.
  const S u1 = c1 * k1, v1 = s1 * k1, u2 = c2 * k2, v2 = s2 * k2;
  const S ca = tr.ca, sa = tr.sa, sb = tr.sb, cb = tr.cb;
  ChainStates<S> ch;
  ch[0].s = Vec3<S>(r(0, 1), c1, s1);
  ch[0].p = Vec3<S>(S(0), -v1, u1);
  ch[0].np = Vec3<S>(S(0), -u1, -v1);
  ch[0].m = Vec3<S>(h1, -r(0, 1) * u1, -r(0, 1) * v1);
  ch[0].a = -h1;
  ch[0].sn = r(0, 1);
  ch[1].s = Vec3<S>(s2, r(1, 2), c2);
  ch[1].p = Vec3<S>(u2, S(0), -v2);
  ch[1].np = Vec3<S>(-v2, S(0), -u2);
  ch[1].m = Vec3<S>(-r(1, 2) * v2, h2, -r(1, 2) * u2);
  ch[1].a = -h2;
  ch[1].sn = r(1, 2);
  ch[2].s = Vec3<S>(-r(0, 0), -r(1, 0), sb);
  ch[2].p = Vec3<S>(sigma3 * sa, -sigma3 * ca, S(0));
  ch[2].np = Vec3<S>(-sigma3 * ca, -sigma3 * sa, S(0));
  ch[2].m = Vec3<S>(sigma3 * sb * ca, sigma3 * sb * sa, h3);
  ch[2].a = h3;
  ch[2].sn = -sb;
  const Vec3<S> inv_a(-k1, -k2, sigma3 * sec_b);

  // M^-1 and det M from the rows m_i.
  const Vec3<S>& m0 = ch[0].m;
  const Vec3<S>& m1 = ch[1].m;
  const Vec3<S>& m2 = ch[2].m;
  const Vec3<S> x0 = cross3(m1, m2);
  const S det_m = dot3(m0, x0);
  out.jac.a_margin = h1 < h2 ? (h1 < h3 ? h1 : h3) : (h2 < h3 ? h2 : h3);
  out.jac.b_margin = abs(det_m);
  if (!(out.jac.b_margin >= t)) {
    out.status = KinStatus::kSingular;
    return out;
  }
  Mat3<S> m_inv;
  if (parts.torques || parts.jacobians) {
    const Vec3<S> x1 = cross3(m2, m0), x2 = cross3(m0, m1);
    const S inv_det = S(1) / det_m;
    m_inv = rows3<S>(x0(0) * inv_det, x1(0) * inv_det, x2(0) * inv_det,  //
                     x0(1) * inv_det, x1(1) * inv_det, x2(1) * inv_det,  //
                     x0(2) * inv_det, x1(2) * inv_det, x2(2) * inv_det);
  }

  // A, B = M E (E's columns e_z, u = Rz(alpha) e_y = (-sa, ca, 0), v = R e_x), J = -E^-1 M^-1 A.
  const S e0 = r(0, 0), e1 = r(1, 0), e2 = r(2, 0);  // R e_x, E's third column
  if (parts.jacobians) {
    out.jac.A = Mat3<S>::Zero();
    out.jac.A(0, 0) = ch[0].a;
    out.jac.A(1, 1) = ch[1].a;
    out.jac.A(2, 2) = ch[2].a;
    const S tb = sb * sec_b;
    for (int i = 0; i < 3; ++i) {
      const Vec3<S>& mi = ch[static_cast<std::size_t>(i)].m;
      out.jac.B(i, 0) = mi(2);
      out.jac.B(i, 1) = ca * mi(1) - sa * mi(0);
      out.jac.B(i, 2) = e0 * mi(0) + e1 * mi(1) + e2 * mi(2);
    }
    for (int c = 0; c < 3; ++c) {
      const S a = ch[static_cast<std::size_t>(c)].a;
      const S xa = m_inv(0, c) * a, ya = m_inv(1, c) * a, za = m_inv(2, c) * a;
      const S u = ca * xa + sa * ya;
      out.jac.J(0, c) = -(tb * u + za);
      out.jac.J(1, c) = sa * xa - ca * ya;
      out.jac.J(2, c) = -(sec_b * u);
    }
  }

  // Platform rates: omega = E qdot, omegadot = E qddot + Edot qdot (rotation.hpp).
  const S ad = qdot(0), bd = qdot(1), gd = qdot(2);
  const Vec3<S> omega(e0 * gd - sa * bd, e1 * gd + ca * bd, e2 * gd + ad);
  const Vec3<S> omegadot(
      e0 * qddot(2) - sa * qddot(1) - ca * ad * bd - (sa * cb * ad + ca * sb * bd) * gd,
      e1 * qddot(2) + ca * qddot(1) - sa * ad * bd + (ca * cb * ad - sa * sb * bd) * gd,
      e2 * qddot(2) + qddot(0) - cb * bd * gd);

  // Motor rates: A thetadot + M omega = 0 and A thetaddot + M omegadot + h = 0 (jacobian.hpp).
  for (int i = 0; i < 3; ++i) {
    ChainState<S>& c = ch[static_cast<std::size_t>(i)];
    c.thetadot = -dot3(c.m, omega) * inv_a(i);
    c.phidot = dot3(c.p, omega);
    const S h = c.phidot * (dot3(c.s, omega) - S(2) * c.thetadot * c.sn);
    c.thetaddot = -(dot3(c.m, omegadot) + h) * inv_a(i);
    out.thetadot(i) = c.thetadot;
    out.thetaddot(i) = c.thetaddot;
  }
  if (!parts.torques) return out;
  out.tau_link = link_torques_on_loop(d, ch, r, m_inv, omega, omegadot);
  out.tau_motor = motor_torques_for_drives(d.drive, out.tau_link, out.thetadot, out.thetaddot);
  return out;
}

template <typename S>
InverseDynamics<S> inverse_dynamics(const Parameters<S>& p, const Vec3<S>& q, const Vec3<S>& qdot,
                                    const Vec3<S>& qddot) {
  return inverse_dynamics(make_dynamics_model(p), q, qdot, qddot);
}

}  // namespace hip::model
