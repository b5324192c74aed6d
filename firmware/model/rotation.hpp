// firmware/model/rotation.hpp: the platform orientation R(q) of paper eq. 4 and the map from
// Euler-angle rates to the platform's angular velocity.
//
// q = (alpha, beta, gamma), R = Rz(alpha) Ry(beta) Rx(gamma) exactly as printed in eq. 4
// (intrinsic z-y'-x''). The angular velocity of the platform in the base frame is
//   omega = alphadot e_z + betadot Rz(alpha) e_y + gammadot Rz(alpha) Ry(beta) e_x = E(q) qdot,
// so the columns of E are the three rotation axes, each in the base frame. det E = -cos(beta):
// E (and with it every q-space quantity) is singular at beta = +-pi/2, a property of the Euler
// chart, not of the mechanism. Written by hand because it is four lines of trigonometry.
#pragma once

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>

#include "firmware/model/parameters.hpp"
#include "firmware/model/trig.hpp"

namespace hip::model {

// Sines and cosines of the three Euler angles, evaluated once and shared by R, E and Edot (each
// of which would otherwise call sin/cos again: trigonometry dominates the model's cycle cost).
template <typename S>
struct EulerTrig {
  S ca = S(1), sa = S(0), cb = S(1), sb = S(0), cg = S(1), sg = S(0);
};

// sin_cos (trig.hpp): <cmath>'s values to about an ulp, at a fraction of their cost.
template <typename S>
EulerTrig<S> euler_trig(const Vec3<S>& q) {
  const SinCos<S> a = sin_cos(q(0)), b = sin_cos(q(1)), g = sin_cos(q(2));
  EulerTrig<S> t;
  t.ca = a.c;
  t.sa = a.s;
  t.cb = b.c;
  t.sb = b.s;
  t.cg = g.c;
  t.sg = g.s;
  return t;
}

// R(q) = Rz(alpha) Ry(beta) Rx(gamma), paper eq. 4.
template <typename S>
Mat3<S> rotation(const EulerTrig<S>& t) {
  const S ca = t.ca, sa = t.sa, cb = t.cb, sb = t.sb, cg = t.cg, sg = t.sg;
  Mat3<S> r;
  r = rows3<S>(ca * cb, ca * sb * sg - sa * cg, ca * sb * cg + sa * sg,  //
               sa * cb, sa * sb * sg + ca * cg, sa * sb * cg - ca * sg,  //
               -sb, cb * sg, cb * cg);
  return r;
}

template <typename S>
Mat3<S> rotation(const Vec3<S>& q) {
  return rotation(euler_trig(q));
}

// E(q): omega_platform (base frame) = E(q) qdot.
template <typename S>
Mat3<S> angular_velocity_matrix(const EulerTrig<S>& t) {
  Mat3<S> e;
  e = rows3<S>(S(0), -t.sa, t.ca * t.cb,  //
               S(0), t.ca, t.sa * t.cb,   //
               S(1), S(0), -t.sb);
  return e;
}

template <typename S>
Mat3<S> angular_velocity_matrix(const Vec3<S>& q) {
  return angular_velocity_matrix(euler_trig(q));
}

// dE/dt along qdot, so that omegadot = E(q) qddot + Edot(q, qdot) qdot.
template <typename S>
Mat3<S> angular_velocity_matrix_dot(const EulerTrig<S>& t, const Vec3<S>& qdot) {
  const S ca = t.ca, sa = t.sa, cb = t.cb, sb = t.sb;
  const S ad = qdot(0), bd = qdot(1);
  Mat3<S> ed;
  ed = rows3<S>(S(0), -ca * ad, -sa * cb * ad - ca * sb * bd,  //
                S(0), -sa * ad, ca * cb * ad - sa * sb * bd,   //
                S(0), S(0), -cb * bd);
  return ed;
}

template <typename S>
Mat3<S> angular_velocity_matrix_dot(const Vec3<S>& q, const Vec3<S>& qdot) {
  return angular_velocity_matrix_dot(euler_trig(q), qdot);
}

// The skew-symmetric cross-product matrix [v]x, so that [v]x w = v x w.
template <typename S>
Mat3<S> skew(const Vec3<S>& v) {
  Mat3<S> m;
  m = rows3<S>(S(0), -v(2), v(1),  //
               v(2), S(0), -v(0),  //
               -v(1), v(0), S(0));
  return m;
}

}  // namespace hip::model
