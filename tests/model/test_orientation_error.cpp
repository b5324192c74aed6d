// tests/model/test_orientation_error.cpp: firmware/model/orientation_error.hpp against the angle
// of a known rotation: R(b) = R(a) Rot(axis, phi) has orientation error phi from R(a), in double
// and in float, from large angles down to the small tracking errors the node reports, where the
// acos form it replaces cannot resolve them in float.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "firmware/model/orientation_error.hpp"

namespace hip::model {
namespace {

// The eq. 4 angles of R(a) Rot(axis, phi), recovered from the matrix (R = Rz Ry Rx).
Vec3<double> turned(const Vec3<double>& a, const Vec3<double>& axis, double phi) {
  const Mat3<double> r = rotation(a) * Eigen::AngleAxisd(phi, axis.normalized()).toRotationMatrix();
  return Vec3<double>(std::atan2(r(1, 0), r(0, 0)), std::asin(-r(2, 0)),
                      std::atan2(r(2, 1), r(2, 2)));
}

TEST(OrientationError, DoubleIsTheRotationAngle) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  for (double phi : {1.0, 0.3, 1e-2, 1e-4, 1e-6, 1e-8}) {
    for (int k = 0; k < 20; ++k) {
      const Vec3<double> a(u(rng), u(rng), u(rng));
      const Vec3<double> b = turned(a, Vec3<double>(u(rng), u(rng), u(rng)), phi);
      EXPECT_NEAR(orientation_error(a, b), phi, 1e-15 + 1e-12 * phi) << "phi " << phi;
      EXPECT_NEAR(orientation_error(b, a), phi, 1e-15 + 1e-12 * phi) << "phi " << phi;
    }
  }
  EXPECT_EQ(orientation_error(Vec3<double>(0.1, -0.2, 0.3), Vec3<double>(0.1, -0.2, 0.3)), 0.0);
}

// In float a 1e-4 rad (0.006 deg) error reads within 2 % of itself; the acos form read 0 or
// about 3.5e-4 rad (its floor) for every error this small.
TEST(OrientationError, FloatResolvesSmallErrors) {
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  for (double phi : {0.3, 1e-2, 1e-3, 1e-4}) {
    for (int k = 0; k < 20; ++k) {
      const Vec3<double> a(u(rng), u(rng), u(rng));
      const Vec3<double> b = turned(a, Vec3<double>(u(rng), u(rng), u(rng)), phi);
      const float e = orientation_error(a.cast<float>().eval(), b.cast<float>().eval());
      EXPECT_NEAR(e, phi, 2e-6 + 0.02 * phi) << "phi " << phi;
    }
  }
}

}  // namespace
}  // namespace hip::model
