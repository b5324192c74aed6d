// firmware/model/body_frames.hpp: the frame of every body of the mechanism, stated once. A body's
// mass properties in Parameters (RigidBody: centre of mass, inertia about it) are given in this
// frame, and firmware/model's dynamics, the Simbody plant (sim/plant) and the MuJoCo model
// (sim/mujoco) all take the frame from here, so all three read a parameter set as the same mass
// distribution. Every frame's origin is the centre O; as a matrix, its columns are the body's
// axes in the base frame:
//   proximal link i   [N_i, P_i, N_i x P_i] with N_i the columns of paper eq. 2 (the identity:
//                     N_1 = e_x, N_2 = e_y, N_3 = +e_z) and P_i of eq. 1;
//   distal link i     [P_i, S_i, P_i x S_i] with S_i = R s_i (eq. 3, 5);
//   platform, payload R(q) (eq. 4); the payload is fixed to the platform.
// Eq. 2's N_i is the direction of motor i's axis line; the sense the motor angle turns in is
// eq. 1's: P_3 = (-sin theta_3, -cos theta_3, 0) turns about -e_z. So motor i turns its link about
// the signed axis motor_turn_sign(i) N_i (kinematics.hpp's motor_axis: e_x, e_y, -e_z), which in
// the link's own frame is motor_turn_sign(i) e_x; theta = 0 at home and theta_3 = -alpha stay as
// eq. 1 prints them.
// Plain Eigen and C++17: the Simbody files are compiled as C++17 (sim/plant/CMakeLists.txt) and
// include this header.
#pragma once

#include "firmware/model/parameters.hpp"

namespace hip::model {

// Eq. 2's N_i (i = 0, 1, 2 in code is chain i + 1): e_x, e_y, e_z.
template <typename S>
Vec3<S> frame_axis(int i) {
  return Vec3<S>::Unit(i);
}

// The sense in which eq. 1's theta_i turns about N_i: +1, +1, -1.
template <typename S>
S motor_turn_sign(int i) {
  return i == 2 ? S(-1) : S(1);
}

// The frame [u, v, u x v] of two orthonormal axes u, v.
template <typename S>
Mat3<S> frame_from_axes(const Vec3<S>& u, const Vec3<S>& v) {
  Mat3<S> r;
  r.col(0) = u;
  r.col(1) = v;
  r.col(2) = u.cross(v);
  return r;
}

// Proximal link i with intermediate axis p = P_i: [N_i, P_i, N_i x P_i].
template <typename S>
Mat3<S> proximal_frame(int i, const Vec3<S>& p) {
  return frame_from_axes(frame_axis<S>(i), p);
}

// Distal link i with axes p = P_i, s = S_i: [P_i, S_i, P_i x S_i].
template <typename S>
Mat3<S> distal_frame(const Vec3<S>& p, const Vec3<S>& s) {
  return frame_from_axes(p, s);
}

}  // namespace hip::model
