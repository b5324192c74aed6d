// firmware/model/dynamics.hpp: exact rigid-body dynamics of the whole mechanism (3 proximal
// links, 3 distal links, platform, payload), the paper's section 4 done by virtual work.
//
// Every body b turns about the fixed point O, so Euler's equation about O holds for it:
//   moment needed on b = I_O,b omegadot_b + omega_b x I_O,b omega_b - m_b (R_b c_b) x g,
// with I_O,b = R_b (I_com + m (|c|^2 1 - c c^T)) R_b^T (c the centre of mass in the body frame R_b
// of body_frames.hpp). The closed loops are rigid, so with omega_b = W_b thetadot
// (body_motion.hpp) the principle of virtual work gives the motor-axis torque dual to theta:
//   tau = sum_b W_b^T (I_O,b omegadot_b + omega_b x I_O,b omega_b - m_b (R_b c_b) x g)
//       = Mass(theta, q) thetaddot + bias(theta, q, thetadot).
// No Lagrangian derivatives are formed: the tests check this against power balance and a
// Lagrange route by numerical differentiation of T - V, and sim/mujoco against MuJoCo.
//
// The paper's q-space form. With qdot = J thetadot the virtual work of the motors equals that of
// a generalized force F in q: tau . dtheta = F . dq = F . J dtheta for every dtheta, hence
//   tau = J^T F = J^T (H qddot + C qdot + G).
// The paper writes tau = J (H qddot + C qdot + F_q) (eq. 34-35) while also stating F = G tau with
// G = (J^-1)^T (eq. 33), which solves to tau = J^T F: eq. 34-35 drop the transpose (and J is not
// symmetric here, so the two differ). qspace_dynamics implements tau = J^T F.
//
// The motor side (motor_torques): theta_motor = n theta; the gearhead passes power with
// efficiency eta in the direction it flows, so the motor shaft carries tau_link / (n eta) when
// the motor drives the load (tau_link thetadot >= 0) and tau_link eta / n when the load drives
// the motor; rotor (+ coupling + gear input) inertia J_r adds J_r n thetaddot, viscous and
// Coulomb friction b n thetadot + c sign(thetadot).
// Per cycle: build a DynamicsModel once from the parameters (make_dynamics_model) and call
// inverse_dynamics(model, q, qdot, qddot) (inverse_dynamics.hpp): one evaluation of the
// trigonometry for IK, J, the rates and the torques, the dynamics in the body frames
// (dynamics_model.hpp). The Parameters overloads give the same numbers (to rounding) and build
// the constants on every call.
// Written by hand: no multibody library with closed loops fits the MCU, and this is ~100 lines.
#pragma once

#include <Eigen/Cholesky>
#include <cmath>

#include "firmware/model/body_motion.hpp"
#include "firmware/model/dynamics_model.hpp"
#include "firmware/model/inverse_dynamics.hpp"
#include "firmware/model/jacobian.hpp"
#include "firmware/model/mass_properties.hpp"
#include "firmware/model/parameters.hpp"

namespace hip::model {

template <typename S>
const RigidBody<S>& body_parameters(const Parameters<S>& p, int b) {
  if (b < kDistal1) return p.proximal[static_cast<std::size_t>(b)];
  if (b < kPlatform) return p.distal[static_cast<std::size_t>(b - kDistal1)];
  if (b == kPlatform) return p.platform;
  return p.payload;
}

// Per-body terms in the base frame: inertia about O and the gravity moment about O.
template <typename S>
struct BodyDynamics {
  Mat3<S> inertia_o;       // R (I_com + steiner) R^T
  Vec3<S> gravity_moment;  // (R c) x (m g): the moment gravity exerts about O
};

template <typename S>
BodyDynamics<S> body_dynamics(const Parameters<S>& p, int b, const BodyMotion<S>& m) {
  const RigidBody<S>& rb = body_parameters(p, b);
  BodyDynamics<S> d;
  d.inertia_o = m.rotation * inertia_about_origin(rb) * m.rotation.transpose();
  d.gravity_moment = (m.rotation * rb.com).cross(rb.mass * p.gravity);
  return d;
}

// Rigid-body torque dual to theta (link side, no motor or friction): the inverse dynamics.
// Evaluated in the body frames (dynamics_model.hpp); the body-by-body base-frame sum of the
// header comment is link_torques_reference, kept as the readable statement the tests compare with.
template <typename S>
Vec3<S> link_torques_from(const Parameters<S>& p, const ConstraintGradients<S>& g,
                          const Vec3<S>& thetadot, const Vec3<S>& thetaddot) {
  return link_torques_from(make_dynamics_model(p), g, thetadot, thetaddot);
}

template <typename S>
Vec3<S> link_torques_reference(const Parameters<S>& p, const ConstraintGradients<S>& g,
                               const Vec3<S>& thetadot, const Vec3<S>& thetaddot) {
  const BodyMotions<S> bm = body_motions_from(g, thetadot);
  Vec3<S> tau = Vec3<S>::Zero();
  for (int b = 0; b < kBodyCount; ++b) {
    const BodyMotion<S>& m = bm.body[static_cast<std::size_t>(b)];
    const BodyDynamics<S> d = body_dynamics(p, b, m);
    const Vec3<S> omegadot = m.w * thetaddot + m.alpha0;
    const Vec3<S> moment =
        d.inertia_o * omegadot + m.omega.cross(d.inertia_o * m.omega) - d.gravity_moment;
    tau += m.w.transpose() * moment;
  }
  return tau;
}

template <typename S>
Vec3<S> link_torques(const Parameters<S>& p, const Vec3<S>& theta, const Vec3<S>& q,
                     const Vec3<S>& thetadot, const Vec3<S>& thetaddot) {
  return link_torques_from(p, constraint_gradients(theta, q), thetadot, thetaddot);
}

// theta-space mass matrix (link side, rigid bodies only): sum_b W_b^T I_O,b W_b.
template <typename S>
Mat3<S> mass_matrix(const Parameters<S>& p, const Vec3<S>& theta, const Vec3<S>& q) {
  const BodyMotions<S> bm = body_motions(theta, q, Vec3<S>::Zero().eval());
  Mat3<S> m_theta = Mat3<S>::Zero();
  for (int b = 0; b < kBodyCount; ++b) {
    const BodyMotion<S>& m = bm.body[static_cast<std::size_t>(b)];
    m_theta += m.w.transpose() * body_dynamics(p, b, m).inertia_o * m.w;
  }
  return m_theta;
}

// The mass matrix the motors see on the link side: mass_matrix plus the reflected rotor inertia
// n^2 J_r on the diagonal (the variant the computed-torque feedforward and a stiff plant use).
template <typename S>
Mat3<S> mass_matrix_with_rotors(const Parameters<S>& p, const Vec3<S>& theta, const Vec3<S>& q) {
  Mat3<S> m = mass_matrix(p, theta, q);
  for (int i = 0; i < 3; ++i) {
    const Drive<S>& d = p.drive[static_cast<std::size_t>(i)];
    m(i, i) += d.gear_ratio * d.gear_ratio * d.rotor_inertia;
  }
  return m;
}

// Coriolis/centrifugal plus gravity: link_torques at thetaddot = 0.
template <typename S>
Vec3<S> bias_torques(const Parameters<S>& p, const Vec3<S>& theta, const Vec3<S>& q,
                     const Vec3<S>& thetadot) {
  return link_torques(p, theta, q, thetadot, Vec3<S>::Zero().eval());
}

template <typename S>
Vec3<S> gravity_torques(const Parameters<S>& p, const Vec3<S>& theta, const Vec3<S>& q) {
  const BodyMotions<S> bm = body_motions(theta, q, Vec3<S>::Zero().eval());
  Vec3<S> tau = Vec3<S>::Zero();
  for (int b = 0; b < kBodyCount; ++b) {
    const BodyMotion<S>& m = bm.body[static_cast<std::size_t>(b)];
    tau -= m.w.transpose() * body_dynamics(p, b, m).gravity_moment;
  }
  return tau;
}

// thetaddot from link torques: Mass thetaddot = tau_link - bias (rigid bodies, no rotors).
template <typename S>
Vec3<S> forward_dynamics(const Parameters<S>& p, const Vec3<S>& theta, const Vec3<S>& q,
                         const Vec3<S>& thetadot, const Vec3<S>& tau_link) {
  const Mat3<S> m = mass_matrix(p, theta, q);
  const Vec3<S> rhs = tau_link - bias_torques(p, theta, q, thetadot);
  return m.llt().solve(rhs);
}

template <typename S>
S kinetic_energy(const Parameters<S>& p, const Vec3<S>& theta, const Vec3<S>& q,
                 const Vec3<S>& thetadot) {
  const BodyMotions<S> bm = body_motions(theta, q, thetadot);
  S t = S(0);
  for (int b = 0; b < kBodyCount; ++b) {
    const BodyMotion<S>& m = bm.body[static_cast<std::size_t>(b)];
    t += m.omega.dot(body_dynamics(p, b, m).inertia_o * m.omega) / S(2);
  }
  return t;
}

// Potential energy -sum m g . (R c), zero when every centre of mass is at O's height.
template <typename S>
S potential_energy(const Parameters<S>& p, const Vec3<S>& theta, const Vec3<S>& q) {
  const BodyMotions<S> bm = body_motions(theta, q, Vec3<S>::Zero().eval());
  S v = S(0);
  for (int b = 0; b < kBodyCount; ++b) {
    const RigidBody<S>& rb = body_parameters(p, b);
    v -= rb.mass * p.gravity.dot(bm.body[static_cast<std::size_t>(b)].rotation * rb.com);
  }
  return v;
}

template <typename S>
S sign_of(S x) {
  return x > S(0) ? S(1) : (x < S(0) ? S(-1) : S(0));
}

// Motor shaft torque (motor side, N m) that delivers tau_link at the link: gear with efficiency
// in the direction of power flow, rotor inertia, viscous and Coulomb friction. At thetadot = 0
// the motor is taken to drive the load (the conservative side) and Coulomb friction is 0.
template <typename S>
Vec3<S> motor_torques_for(const Parameters<S>& p, const Vec3<S>& tau_link, const Vec3<S>& thetadot,
                          const Vec3<S>& thetaddot) {
  return motor_torques_for_drives(p.drive, tau_link, thetadot, thetaddot);
}

// Torque each motor shaft must produce for the motion (theta, thetadot, thetaddot).
template <typename S>
Vec3<S> motor_torques(const Parameters<S>& p, const Vec3<S>& theta, const Vec3<S>& q,
                      const Vec3<S>& thetadot, const Vec3<S>& thetaddot) {
  return motor_torques_for(p, link_torques(p, theta, q, thetadot, thetaddot), thetadot, thetaddot);
}

// The same with the parameter set's constants precomputed (make_dynamics_model, at start-up).
template <typename S>
Vec3<S> motor_torques(const DynamicsModel<S>& d, const Vec3<S>& theta, const Vec3<S>& q,
                      const Vec3<S>& thetadot, const Vec3<S>& thetaddot) {
  const Vec3<S> tau_link =
      link_torques_from(d, constraint_gradients(theta, q), thetadot, thetaddot);
  return motor_torques_for_drives(d.drive, tau_link, thetadot, thetaddot);
}

// Link-side forward dynamics with the reflected rotor inertia n^2 J_r included: tau_link here is
// what the gear output delivers beyond the rotor's own inertia (n eta-adjusted shaft torque minus
// friction). The plant stand-in for a stiff direct drive, where rotor inertia is not negligible.
template <typename S>
Vec3<S> forward_dynamics_with_rotors(const Parameters<S>& p, const Vec3<S>& theta, const Vec3<S>& q,
                                     const Vec3<S>& thetadot, const Vec3<S>& tau_link) {
  const Mat3<S> m = mass_matrix_with_rotors(p, theta, q);
  return m.llt().solve(Vec3<S>(tau_link - bias_torques(p, theta, q, thetadot)));
}

// The paper's q-space form: tau = J^T (H qddot + C qdot + G).
template <typename S>
struct QSpaceDynamics {
  Mat3<S> H = Mat3<S>::Zero();  // symmetric positive definite
  Mat3<S> C = Mat3<S>::Zero();  // C qdot = Coriolis/centrifugal generalized force
  Vec3<S> G = Vec3<S>::Zero();  // gravity generalized force
};

// H = J^-T Mass J^-1, G = J^-T gravity_torques; C qdot = J^-T (Mass thetaddot_0 + velocity bias)
// with thetaddot_0 the motor acceleration that qddot = 0 needs. That force c(qdot) is a quadratic
// form in qdot; C is the matrix of its symmetric bilinear form taken at (qdot, .), obtained
// exactly by polarization: C e_k = (c(qdot + s e_k) - c(qdot - s e_k)) / (4 s), so C qdot =
// c(qdot).
template <typename S>
QSpaceDynamics<S> qspace_dynamics(const Parameters<S>& p, const Vec3<S>& theta, const Vec3<S>& q,
                                  const Vec3<S>& qdot) {
  const Jacobians<S> jac = jacobians(theta, q);
  const Mat3<S> j_inv = -(jac.A.diagonal().cwiseInverse().asDiagonal() * jac.B);
  const Mat3<S> j_inv_t = j_inv.transpose();
  const Mat3<S> m = mass_matrix(p, theta, q);
  const Vec3<S> g_theta = gravity_torques(p, theta, q);
  auto coriolis = [&](const Vec3<S>& v) -> Vec3<S> {
    const Vec3<S> td = j_inv * v;
    const Vec3<S> tdd0 = theta_accel(theta, q, v, Vec3<S>::Zero().eval());
    const Vec3<S> velocity_bias = bias_torques(p, theta, q, td) - g_theta;
    return j_inv_t * (m * tdd0 + velocity_bias);
  };
  QSpaceDynamics<S> out;
  out.H = j_inv_t * m * j_inv;
  out.G = j_inv_t * g_theta;
  const S s = qdot.cwiseAbs().maxCoeff() > S(1) ? qdot.cwiseAbs().maxCoeff() : S(1);
  for (int k = 0; k < 3; ++k) {
    const Vec3<S> e = Vec3<S>::Unit(k) * s;
    out.C.col(k) = (coriolis(Vec3<S>(qdot + e)) - coriolis(Vec3<S>(qdot - e))) / (S(4) * s);
  }
  return out;
}

}  // namespace hip::model
