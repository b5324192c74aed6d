// firmware/model/jacobian.hpp: velocity and acceleration kinematics, paper eq. 7-8, derived from
// the constraint f(theta, q) = P_i . S_i = 0 of eq. 6 itself.
//
// First derivative: A thetadot + B qdot = 0 with
//   A = df/dtheta = diag((N_i x P_i) . S_i)                 (P_i turns about N_i)
//   B = df/dq     = M E(q),  M rows (S_i x P_i)^T           (S_i turns with omega = E qdot)
//   J = -B^-1 A,  qdot = J thetadot                         (eq. 7).
// Second derivative (exact, no finite differences): with omega = E qdot and
// omegadot = E qddot + Edot qdot, differentiating P_i . S_i twice gives
//   A thetaddot + M omegadot + h = 0,
//   h_i = 2 thetadot_i (N_i x P_i) . (omega x S_i) + P_i . (omega x (omega x S_i))
// (the term -thetadot_i^2 P_i . S_i vanishes on f = 0). theta_accel and q_accel solve it.
//
// The printed eq. 8 has typos (checked symbolically against df/dq; A and B here are also tested
// against finite differences of f):
//   B11: "s theta s beta s gamma c alpha_1": the subscript 1 belongs to s theta (value right).
//   B12: correct.
//   B13: "s theta1 s alpha beta c gamma" should read s theta1 s alpha s beta c gamma, and the last
//        term is c theta1 c beta c gamma (the printed c alpha is spurious).
//   B21, B22, B23: the whole printed row is -df_2/dq (while the printed A22 is not negated
//        consistently), and B23's last term "c theta2 s beta s lambda" is c theta2 c alpha s beta
//        s gamma (lambda for gamma, c alpha missing).
//   B31: "-s theta3 s alpha beta - c theta3 c alpha c beta" is
//        -s theta3 s alpha c beta + c theta3 c alpha c beta.
//   B32: the second term's sign: -s theta3 c alpha s beta - c theta3 s alpha s beta.
//   B33 = 0: correct.
// (The printed A is not df/dtheta either: A11 uses S_2's components, A22 has c alpha c beta where
// c beta c gamma belongs and the wrong sign, and the printed A33 equals -cos(beta) cos(alpha +
// theta3), the negative of df_3/dtheta_3. Signs of whole rows do not change J; the other slips do.)
//
// Singularity margins, both dimensionless in [0, 1]:
//   a_margin = min_i |A_ii|: |A_ii| = |(N_i x P_i) . S_i| is the sine of the angle between S_i
//     and N_i (<= 1 for unit vectors); 0 where the inverse kinematics is singular.
//   b_margin = |det M| = |det B| / |det E|: each row of M is a unit vector (S_i perpendicular
//     to P_i), so |det M| <= 1 (Hadamard); it vanishes at a type-2 (direct-kinematic)
//     singularity, where the platform gains a motion the locked motors do not resist. It leaves
//     out the Euler chart's own singularity det E = -cos(beta) = 0 on purpose: there S_3 = -R e_x
//     is parallel to N_3 = -e_z, a type-1 singularity, and a_margin <= |A_33| <= |N_3 x S_3| =
//     |cos(beta)| already reports it. Both margins are properties of the mechanism, not of q's
//     coordinates.
// Written by hand: the derivatives are specific to this mechanism.
#pragma once

#include <cmath>

#include "firmware/model/kinematics.hpp"
#include "firmware/model/parameters.hpp"
#include "firmware/model/rotation.hpp"

namespace hip::model {

template <typename S>
struct Jacobians {
  Mat3<S> A = Mat3<S>::Zero();  // df/dtheta
  Mat3<S> B = Mat3<S>::Zero();  // df/dq
  Mat3<S> J = Mat3<S>::Zero();  // qdot = J thetadot; zero when a margin is exactly 0
  S a_margin = S(0);
  S b_margin = S(0);
};

// A, B, J and the margins from evaluated constraint gradients.
template <typename S>
Jacobians<S> jacobians_from(const ConstraintGradients<S>& g) {
  using std::abs;
  Jacobians<S> j;
  j.A = g.a_diag.asDiagonal();
  j.B = g.b;
  j.a_margin = g.a_diag.cwiseAbs().minCoeff();
  j.b_margin = abs(g.m.determinant());
  if (g.b.determinant() != S(0)) j.J = -g.b.inverse() * j.A;
  return j;
}

// A, B, J and the margins at (theta, q). J is only meaningful where both margins are above
// singular_threshold<S>(); callers check the margins (the controller with its own threshold).
// The same holds for every rate and acceleration map below (they divide by A_ii or invert M).
template <typename S>
Jacobians<S> jacobians(const Vec3<S>& theta, const Vec3<S>& q) {
  return jacobians_from(constraint_gradients(theta, q));
}

// h of the second-derivative identity A thetaddot + M omegadot + h = 0 (see the header comment).
template <typename S>
Vec3<S> constraint_accel_bias(const ConstraintGradients<S>& g, const Vec3<S>& thetadot,
                              const Vec3<S>& omega) {
  Vec3<S> h;
  for (int i = 0; i < 3; ++i) {
    const Vec3<S> ni = g.n.col(i), pi = g.p.col(i), si = g.s.col(i);
    const Vec3<S> sdot = omega.cross(si);
    h(i) = S(2) * thetadot(i) * ni.cross(pi).dot(sdot) + pi.dot(omega.cross(sdot));
  }
  return h;
}

// thetadot = -A^-1 B qdot (the inverse of eq. 7, without forming J).
template <typename S>
Vec3<S> theta_rate_from(const ConstraintGradients<S>& g, const Vec3<S>& qdot) {
  return -(g.b * qdot).cwiseQuotient(g.a_diag);
}

template <typename S>
Vec3<S> theta_rate(const Vec3<S>& theta, const Vec3<S>& q, const Vec3<S>& qdot) {
  return theta_rate_from(constraint_gradients(theta, q), qdot);
}

// thetaddot from the second derivative of f: A thetaddot = -(M omegadot + h). g must have been
// evaluated at q (its stored sines and cosines of q give Edot).
template <typename S>
Vec3<S> theta_accel_from(const ConstraintGradients<S>& g, const Vec3<S>& /*q*/, const Vec3<S>& qdot,
                         const Vec3<S>& qddot) {
  const Vec3<S> thetadot = theta_rate_from(g, qdot);
  const Vec3<S> omega = g.e * qdot;
  const Vec3<S> omegadot = g.e * qddot + angular_velocity_matrix_dot(g.trig, qdot) * qdot;
  const Vec3<S> h = constraint_accel_bias(g, thetadot, omega);
  return -(g.m * omegadot + h).cwiseQuotient(g.a_diag);
}

template <typename S>
Vec3<S> theta_accel(const Vec3<S>& theta, const Vec3<S>& q, const Vec3<S>& qdot,
                    const Vec3<S>& qddot) {
  return theta_accel_from(constraint_gradients(theta, q), q, qdot, qddot);
}

// qddot from the same identity: M omegadot = -(A thetaddot + h), qddot = E^-1 (omegadot - Edot
// qdot).
template <typename S>
Vec3<S> q_accel(const Vec3<S>& theta, const Vec3<S>& q, const Vec3<S>& thetadot,
                const Vec3<S>& thetaddot) {
  const ConstraintGradients<S> g = constraint_gradients(theta, q);
  const Mat3<S> m_inv = g.m.inverse();
  const Vec3<S> omega = -m_inv * g.a_diag.cwiseProduct(thetadot);
  const Vec3<S> qdot = g.e.inverse() * omega;
  const Vec3<S> h = constraint_accel_bias(g, thetadot, omega);
  const Vec3<S> omegadot = -m_inv * (g.a_diag.cwiseProduct(thetaddot) + h);
  return g.e.inverse() * (omegadot - angular_velocity_matrix_dot(g.trig, qdot) * qdot);
}

}  // namespace hip::model
