// firmware/model/body_motion.hpp: orientation and angular velocity/acceleration of every body of
// the mechanism (3 proximal links, 3 distal links, platform, payload) as functions of the motor
// state: the kinematic half of the dynamics in dynamics.hpp. Every body turns about O, so its
// motion is its orientation R_b and omega_b = W_b(theta, q) thetadot,
// omegadot_b = W_b thetaddot + alpha0_b(theta, q, thetadot). The frames are body_frames.hpp's;
// below, N_i is the signed motor axis of kinematics.hpp (e_x, e_y, -e_z).
//
//   proximal i: frame [e_i, P_i, e_i x P_i] (eq. 2's axis), omega = thetadot_i N_i.
//   platform:   frame R(q). From A thetadot + M omega_p = 0 (jacobian.hpp: B = M E, so
//               E J = -M^-1 A): omega_p = -M^-1 A thetadot, free of the Euler chart, and
//               omegadot_p = -M^-1 (A thetaddot + h).
//   distal i:   frame [P_i, S_i, P_i x S_i]. It hinges on the proximal link about P_i, so
//               omega_d = thetadot_i N_i + phidot P_i; it also hinges on the platform about S_i,
//               so (omega_p - omega_d) is parallel to S_i, and dotting with P_i (P_i . N_i = 0,
//               P_i . S_i = 0) gives phidot = P_i . omega_p:
//                 omega_d = thetadot_i N_i + P_i P_i^T omega_p,
//                 omegadot_d = thetaddot_i N_i + Pdot_i (P_i . omega_p)
//                              + P_i (Pdot_i . omega_p + P_i . omegadot_p),
//               with Pdot_i = thetadot_i N_i x P_i.
//   payload:    fixed to the platform, frame R(q).
// Written by hand: the mechanism's own closed forms.
#pragma once

#include <array>

#include "firmware/model/body_frames.hpp"
#include "firmware/model/jacobian.hpp"
#include "firmware/model/kinematics.hpp"
#include "firmware/model/parameters.hpp"
#include "firmware/model/rotation.hpp"

namespace hip::model {

// Body indices in BodyMotions::body.
enum BodyIndex : int {
  kProximal1 = 0,
  kProximal2 = 1,
  kProximal3 = 2,
  kDistal1 = 3,
  kDistal2 = 4,
  kDistal3 = 5,
  kPlatform = 6,
  kPayload = 7,
  kBodyCount = 8
};

template <typename S>
struct BodyMotion {
  Mat3<S> rotation = Mat3<S>::Identity();  // body frame -> base frame
  Mat3<S> w = Mat3<S>::Zero();             // omega = w thetadot
  Vec3<S> omega = Vec3<S>::Zero();         // rad/s, base frame
  Vec3<S> alpha0 = Vec3<S>::Zero();        // rad/s^2: omegadot at thetaddot = 0
};

template <typename S>
struct BodyMotions {
  std::array<BodyMotion<S>, kBodyCount> body{};
};

template <typename S>
BodyMotions<S> body_motions_from(const ConstraintGradients<S>& g, const Vec3<S>& thetadot) {
  const Mat3<S> m_inv = g.m.inverse();
  const Mat3<S> w_platform = -m_inv * g.a_diag.asDiagonal();
  const Vec3<S> omega_p = w_platform * thetadot;
  const Vec3<S> alpha0_p = -m_inv * constraint_accel_bias(g, thetadot, omega_p);

  BodyMotions<S> out;
  BodyMotion<S>& platform = out.body[kPlatform];
  platform.rotation = g.r;
  platform.w = w_platform;
  platform.omega = omega_p;
  platform.alpha0 = alpha0_p;
  out.body[kPayload] = platform;

  for (int i = 0; i < 3; ++i) {
    const Vec3<S> n = g.n.col(i), p = g.p.col(i), s = g.s.col(i);
    BodyMotion<S>& prox = out.body[kProximal1 + i];
    prox.rotation = proximal_frame(i, p);
    prox.w = Mat3<S>::Zero();
    prox.w.col(i) = n;
    prox.omega = thetadot(i) * n;
    prox.alpha0 = Vec3<S>::Zero();

    BodyMotion<S>& dist = out.body[kDistal1 + i];
    const Vec3<S> pdot = thetadot(i) * n.cross(p);
    dist.rotation = distal_frame(p, s);
    dist.w = p * (p.transpose() * w_platform);
    dist.w.col(i) += n;
    dist.omega = thetadot(i) * n + p * p.dot(omega_p);
    dist.alpha0 = pdot * p.dot(omega_p) + p * (pdot.dot(omega_p) + p.dot(alpha0_p));
  }
  return out;
}

template <typename S>
BodyMotions<S> body_motions(const Vec3<S>& theta, const Vec3<S>& q, const Vec3<S>& thetadot) {
  return body_motions_from(constraint_gradients(theta, q), thetadot);
}

}  // namespace hip::model
