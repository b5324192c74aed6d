// sim/plant/chain_pose.hpp: the mechanism's geometry as the Simbody model needs it, from
// firmware/model/kinematics.hpp (paper eq. 1-6): the joint axes at the home pose, and for a
// platform pose q with rates qdot the orientation of every body and every pin rate.
//
// Kept apart from mechanism.cpp on purpose: Simbody 3.7's headers do not compile as C++20 (its
// index types' operator== becomes ambiguous with C++20's reversed candidates), so mechanism.cpp is
// built as C++17 and must not see firmware/model's C++20 headers; this interface is plain Eigen.
#pragma once

#include <Eigen/Core>
#include <array>

namespace hip::sim {

struct MechanismAxes {
  Eigen::Matrix3d n;        // columns N_i, signed motor axes
  Eigen::Matrix3d p0;       // columns P_i at theta = 0
  Eigen::Matrix3d s0;       // columns S_i at q = 0 (base frame)
  Eigen::Matrix3d s_local;  // columns s_i in the platform frame
};

// Body orientations (columns = body frame axes in the base frame) and pin rates for one pose.
struct ChainPose {
  Eigen::Vector3d theta;  // proximal pin angles (closed-form inverse kinematics)
  std::array<Eigen::Matrix3d, 3>
      proximal;                           // model::proximal_frame (firmware/model/body_frames.hpp)
  std::array<Eigen::Matrix3d, 3> distal;  // model::distal_frame
  Eigen::Matrix3d platform;               // R(q)
  // Per chain (thetadot_i, phidot_i, psidot_i): omega_platform = thetadot N + phidot P + psidot S.
  std::array<Eigen::Vector3d, 3> rates;
};

MechanismAxes mechanism_axes();

// Throws std::invalid_argument (one line naming the problem) for a non-finite, singular or
// unreachable pose.
ChainPose chain_pose(const Eigen::Vector3d& q, const Eigen::Vector3d& qdot);

// Euler angles of paper eq. 4 (R = Rz(alpha) Ry(beta) Rx(gamma)) of a rotation, cos(beta) > 0.
Eigen::Vector3d euler_angles(const Eigen::Matrix3d& r);

}  // namespace hip::sim
