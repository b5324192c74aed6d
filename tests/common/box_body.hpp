// tests/common/box_body.hpp: a physical rigid body for the dynamics tests: a solid box of given
// mass and edge lengths, centre of mass anywhere, its principal axes turned by a fixed rotation,
// so the inertia tensor is full (every product non-zero) and still a real body's (positive
// definite, triangle inequality), as MuJoCo's compiler and Simbody require.
#pragma once

#include <Eigen/Geometry>

#include "firmware/model/parameters.hpp"

namespace hip::test {

inline model::RigidBody<double> box_body(double mass, const Eigen::Vector3d& com,
                                         const Eigen::Vector3d& size, const Eigen::Vector3d& axis,
                                         double angle) {
  model::RigidBody<double> b;
  b.mass = mass;
  b.com = com;
  const Eigen::Vector3d s2 = size.cwiseProduct(size);
  const Eigen::Vector3d principal =
      mass / 12.0 * Eigen::Vector3d(s2(1) + s2(2), s2(0) + s2(2), s2(0) + s2(1));
  const Eigen::Matrix3d r = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  b.inertia = r * principal.asDiagonal() * r.transpose();
  return b;
}

}  // namespace hip::test
