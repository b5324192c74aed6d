// tests/mujoco/test_parameters.hpp: a parameter set that exercises every term of the rigid-body
// dynamics: every body with its own mass, a centre of mass off every axis of its frame and a full
// (non-diagonal) inertia tensor, plus a heavy off-centre payload and a tilted gravity vector.
// The tensors are those of solid boxes turned by a fixed rotation (tests/common/box_body.hpp).
#pragma once

#include "firmware/model/parameters.hpp"
#include "tests/common/box_body.hpp"

namespace hip::test {

inline model::Parameters<double> off_centre_parameters() {
  model::Parameters<double> p;
  for (int i = 0; i < 3; ++i) {
    const double k = 1.0 + 0.17 * i;
    p.proximal[i] = box_body(0.21 * k, Eigen::Vector3d(0.031 * k, 0.052, -0.013 * k),
                             Eigen::Vector3d(0.012, 0.09 * k, 0.01),
                             Eigen::Vector3d(1.0, 0.3 * k, -0.5), 0.4 + 0.3 * i);
    p.distal[i] = box_body(0.34 / k, Eigen::Vector3d(0.047, 0.061 / k, 0.018 * k),
                           Eigen::Vector3d(0.014 * k, 0.11, 0.012),
                           Eigen::Vector3d(-0.2, 1.0, 0.4 * k), 1.1 - 0.2 * i);
  }
  p.platform = box_body(0.55, Eigen::Vector3d(0.012, -0.021, 0.034),
                        Eigen::Vector3d(0.08, 0.06, 0.02), Eigen::Vector3d(0.3, -0.4, 1.0), 0.7);
  p.payload = box_body(2.3, Eigen::Vector3d(0.035, 0.02, -0.21), Eigen::Vector3d(0.07, 0.08, 0.4),
                       Eigen::Vector3d(1.0, 1.0, 0.2), 0.25);
  p.gravity = Eigen::Vector3d(0.4, -0.7, -9.78);
  return p;
}

}  // namespace hip::test
