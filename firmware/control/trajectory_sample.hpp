// firmware/control/trajectory_sample.hpp: what every q-space trajectory gives per cycle: the
// desired platform orientation q = (alpha, beta, gamma) (R = Rz(alpha) Ry(beta) Rx(gamma), paper
// eq. 4) and its first two time derivatives, in rad, rad/s, rad/s^2.
#pragma once

#include "firmware/model/parameters.hpp"

namespace hip::control {

template <typename S>
using Vec3 = model::Vec3<S>;

template <typename S>
struct TrajectorySample {
  Vec3<S> q = Vec3<S>::Zero();
  Vec3<S> qdot = Vec3<S>::Zero();
  Vec3<S> qddot = Vec3<S>::Zero();
};

// Limits a planner respects, per q axis (the same bound on each of alpha, beta, gamma).
template <typename S>
struct MotionLimits {
  S max_velocity = S(1.5);      // rad/s
  S max_acceleration = S(6.0);  // rad/s^2
  S min_duration = S(0.2);      // s, shortest planned segment (keeps jerk finite)
};

}  // namespace hip::control
