// tests/model/test_jacobian.cpp: A, B, J (paper eq. 7-8) and the exact acceleration maps
// against central finite differences of the position kinematics.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "firmware/model/jacobian.hpp"
#include "firmware/model/kinematics.hpp"

namespace hip::model {
namespace {

Vec3<double> fk(const Vec3<double>& theta, const Vec3<double>& guess) {
  const FkResult<double> r = forward_kinematics(theta, guess);
  EXPECT_EQ(r.status, KinStatus::kOk);
  return r.q;
}

std::vector<Vec3<double>> test_poses() {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-0.8, 0.8);
  std::vector<Vec3<double>> poses{Vec3<double>::Zero(), Vec3<double>(0.5, 0.0, 0.0),
                                  Vec3<double>(0.0, 0.5, 0.0), Vec3<double>(0.0, 0.0, 0.5)};
  while (poses.size() < 60) {
    const Vec3<double> q(u(rng), u(rng), u(rng));
    const Jacobians<double> j = jacobians(inverse_kinematics(q).theta, q);
    if (j.a_margin > 0.2 && j.b_margin > 0.2) poses.push_back(q);
  }
  return poses;
}

TEST(Jacobian, AandBAreTheDerivativesOfTheConstraint) {
  const double h = 1e-6;
  for (const Vec3<double>& q : test_poses()) {
    const Vec3<double> theta = inverse_kinematics(q).theta;
    const Jacobians<double> j = jacobians(theta, q);
    for (int k = 0; k < 3; ++k) {
      const Vec3<double> e = Vec3<double>::Unit(k) * h;
      const Vec3<double> da =
          (constraint<double>(theta + e, q) - constraint<double>(theta - e, q)) / (2 * h);
      const Vec3<double> db =
          (constraint<double>(theta, q + e) - constraint<double>(theta, q - e)) / (2 * h);
      EXPECT_LT((da - j.A.col(k)).norm(), 1e-9);
      EXPECT_LT((db - j.B.col(k)).norm(), 1e-9);
    }
  }
}

TEST(Jacobian, JMatchesFiniteDifferencesOfForwardKinematics) {
  const double h = 1e-6;
  for (const Vec3<double>& q : test_poses()) {
    const Vec3<double> theta = inverse_kinematics(q).theta;
    const Jacobians<double> j = jacobians(theta, q);
    for (int k = 0; k < 3; ++k) {
      const Vec3<double> e = Vec3<double>::Unit(k) * h;
      const Vec3<double> col = (fk(theta + e, q) - fk(theta - e, q)) / (2 * h);
      EXPECT_LT((col - j.J.col(k)).norm(), 1e-8 * std::max(1.0, j.J.norm()));
    }
  }
}

TEST(Jacobian, ThetaRateInvertsJ) {
  for (const Vec3<double>& q : test_poses()) {
    const Vec3<double> theta = inverse_kinematics(q).theta;
    const Vec3<double> qdot(0.3, -1.2, 0.7);
    const Vec3<double> td = theta_rate(theta, q, qdot);
    EXPECT_LT((jacobians(theta, q).J * td - qdot).norm(), 1e-12);
  }
}

TEST(Jacobian, ThetaAccelMatchesFiniteDifferencesAlongAPath) {
  // q(t) = q0 + v t + a t^2 / 2; theta(t) = IK(q(t)); thetaddot by a central second difference.
  const double h = 1e-4;
  const Vec3<double> v(0.7, -0.4, 1.1), a(-2.0, 1.5, 0.8);
  for (const Vec3<double>& q0 : test_poses()) {
    auto theta_at = [&](double t) {
      return inverse_kinematics<double>(q0 + v * t + a * (t * t / 2)).theta;
    };
    const Vec3<double> fd = (theta_at(h) - 2 * theta_at(0) + theta_at(-h)) / (h * h);
    const Vec3<double> fd_rate = (theta_at(h) - theta_at(-h)) / (2 * h);
    const Vec3<double> theta = theta_at(0);
    EXPECT_LT((theta_rate(theta, q0, v) - fd_rate).norm(), 1e-7);
    EXPECT_LT((theta_accel(theta, q0, v, a) - fd).norm(), 1e-5 * std::max(1.0, fd.norm()));
  }
}

TEST(Jacobian, QAccelMatchesFiniteDifferencesAlongAPath) {
  const double h = 1e-4;
  const Vec3<double> w(0.5, -0.9, 0.6), b(1.2, 0.4, -1.7);
  for (const Vec3<double>& q0 : test_poses()) {
    const Vec3<double> th0 = inverse_kinematics(q0).theta;
    auto q_at = [&](double t) { return fk(th0 + w * t + b * (t * t / 2), q0); };
    const Vec3<double> fd = (q_at(h) - 2 * q0 + q_at(-h)) / (h * h);
    EXPECT_LT((q_accel(th0, q0, w, b) - fd).norm(), 1e-5 * std::max(1.0, fd.norm()));
    // And the two maps are inverse to each other.
    const Vec3<double> qd = jacobians(th0, q0).J * w;
    EXPECT_LT((theta_accel(th0, q0, qd, q_accel(th0, q0, w, b)) - b).norm(), 1e-10);
  }
}

TEST(Jacobian, MarginsAreOneAtHomeAndVanishAtSingularities) {
  const Vec3<double> zero = Vec3<double>::Zero();
  const Jacobians<double> home = jacobians(zero, zero);
  EXPECT_NEAR(home.a_margin, 1.0, 1e-15);
  EXPECT_NEAR(home.b_margin, 1.0, 1e-15);
  // Approaching beta = pi/2 along the home branch, chain 3 folds (A_33 -> 0).
  const Vec3<double> q(0.0, 1.5707, 0.0);
  const Jacobians<double> near = jacobians(inverse_kinematics(q).theta, q);
  EXPECT_LT(near.a_margin, 1e-3);
  EXPECT_LT(near.b_margin, 1e-3);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int k = 0; k < 1000; ++k) {
    const Vec3<double> qq(u(rng), u(rng), u(rng));
    const Jacobians<double> j = jacobians(inverse_kinematics(qq).theta, qq);
    EXPECT_GE(j.a_margin, 0.0);
    EXPECT_LE(j.a_margin, 1.0 + 1e-12);
    EXPECT_LE(j.b_margin, 1.0 + 1e-12);
  }
}

}  // namespace
}  // namespace hip::model
