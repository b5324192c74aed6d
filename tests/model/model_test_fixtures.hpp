// tests/model/model_test_fixtures.hpp: shared inputs of the model tests: the paper's trajectory
// (eq. 36) and a parameter set that exercises every term (payload, off-centre centres of mass,
// full inertia tensors).
#pragma once

#include <Eigen/Geometry>
#include <cmath>

#include "firmware/model/default_parameters.hpp"
#include "firmware/model/parameters.hpp"

namespace hip::model::test {

// Paper eq. 36: alpha = -sin(2t + pi)/2 = sin(2t)/2, beta = sin(2t + pi/2)/2 = cos(2t)/2,
// gamma = -sin(2t + pi)/2 = sin(2t)/2 (rad); it starts at beta = 0.5 rad, not at home.
struct TrajectorySample {
  Vec3<double> q, qdot, qddot;
};
inline TrajectorySample paper_trajectory(double t) {
  const double s = std::sin(2 * t), c = std::cos(2 * t);
  return {Vec3<double>(s / 2, c / 2, s / 2), Vec3<double>(c, -s, c),
          Vec3<double>(-2 * s, -2 * c, -2 * s)};
}

// A symmetric positive definite inertia with all products non-zero: R diag(d) R^T.
inline Mat3<double> full_inertia(double a, double b, double c, const Vec3<double>& axis,
                                 double angle) {
  const Mat3<double> r = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  return r * Vec3<double>(a, b, c).asDiagonal() * r.transpose();
}

inline Parameters<double> rich_parameters() {
  Parameters<double> p = default_parameters<double>();
  for (std::size_t i = 0; i < 3; ++i) {
    const double k = 1.0 + 0.1 * static_cast<double>(i);
    p.proximal[i].com += Vec3<double>(0.0, 0.0, 0.004 * k);
    p.proximal[i].inertia = full_inertia(4e-5 * k, 6e-5, 7e-5, Vec3<double>(1, 2, 3), 0.4);
    p.distal[i].com += Vec3<double>(0.0, 0.0, -0.006 * k);
    p.distal[i].inertia = full_inertia(2e-4, 3e-4 * k, 4e-4, Vec3<double>(-1, 1, 2), 0.7);
  }
  p.platform.com = Vec3<double>(0.01, -0.015, 0.02);
  p.platform.inertia = full_inertia(2.0e-3, 2.5e-3, 3.0e-3, Vec3<double>(1, -1, 0.5), 0.3);
  p.payload.mass = 1.7;
  p.payload.com = Vec3<double>(0.02, -0.03, -0.09);
  p.payload.inertia = full_inertia(6e-3, 7e-3, 1.5e-3, Vec3<double>(0.2, 1, 0.1), 0.5);
  p.gravity = Vec3<double>(0.3, -0.2, -9.81);
  return p;
}

}  // namespace hip::model::test
