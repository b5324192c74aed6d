// tests/model/test_kinematics.cpp: paper eq. 1-6 (axes, constraint, inverse and forward
// kinematics) in double and float, and the explicit failure statuses.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "firmware/model/jacobian.hpp"
#include "firmware/model/kinematics.hpp"

namespace hip::model {
namespace {

// Random poses in a box around home, kept away from both singularities (the workspace test
// measures how far the singularity-free region extends).
template <typename S>
Vec3<S> random_pose(std::mt19937_64& rng, double half_width) {
  std::uniform_real_distribution<double> u(-half_width, half_width);
  while (true) {
    const Vec3<double> q(u(rng), u(rng), u(rng));
    const Jacobians<double> j = jacobians(inverse_kinematics(q).theta, q);
    if (j.a_margin > 0.1 && j.b_margin > 0.1) return q.cast<S>();
  }
}

TEST(Kinematics, AxesAtHomeAreOrthonormalAndSatisfyTheConstraint) {
  const Vec3<double> zero = Vec3<double>::Zero();
  const Mat3<double> p = intermediate_axes(zero);
  EXPECT_TRUE(p.col(0).isApprox(Vec3<double>::UnitZ()));
  EXPECT_TRUE(p.col(1).isApprox(Vec3<double>::UnitX()));
  EXPECT_TRUE(p.col(2).isApprox(-Vec3<double>::UnitY()));
  EXPECT_TRUE(platform_axes(zero).isApprox(platform_axes_local<double>()));
  EXPECT_LT(constraint(zero, zero).norm(), 1e-15);
}

TEST(Kinematics, RotationMatchesEquation4AndIsOrthonormal) {
  const Vec3<double> q(0.3, -0.7, 1.1);
  const Mat3<double> r = rotation(q);
  const Mat3<double> ref = (Eigen::AngleAxisd(q(0), Vec3<double>::UnitZ()) *
                            Eigen::AngleAxisd(q(1), Vec3<double>::UnitY()) *
                            Eigen::AngleAxisd(q(2), Vec3<double>::UnitX()))
                               .toRotationMatrix();
  EXPECT_LT((r - ref).norm(), 1e-15);
  EXPECT_LT((r * r.transpose() - Mat3<double>::Identity()).norm(), 1e-15);
}

TEST(Kinematics, IntermediateAxisTurnsAboutTheSignedMotorAxis) {
  // P_i(theta) = Rot(N_i, theta) P_i(0): eq. 1 makes theta_3 a rotation about -e_z.
  const Vec3<double> theta(0.4, -0.9, 0.7);
  const Mat3<double> p = intermediate_axes(theta);
  const Mat3<double> p0 = intermediate_axes(Vec3<double>::Zero().eval());
  for (int i = 0; i < 3; ++i) {
    const Eigen::AngleAxisd rot(theta(i), motor_axis<double>(i));
    EXPECT_LT((rot * p0.col(i) - p.col(i)).norm(), 1e-15) << "chain " << i;
  }
}

TEST(Kinematics, InverseKinematicsSatisfiesTheConstraintAndTheta3IsMinusAlpha) {
  std::mt19937_64 rng(1);
  for (int k = 0; k < 1000; ++k) {
    const Vec3<double> q = random_pose<double>(rng, 1.0);
    const IkResult<double> ik = inverse_kinematics(q);
    ASSERT_EQ(ik.status, KinStatus::kOk);
    EXPECT_LT(constraint(ik.theta, q).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_NEAR(ik.theta(2), -q(0), 1e-14);
  }
}

TEST(Kinematics, InverseKinematicsIsContinuousWithHome) {
  // Along a straight path from home the solution never jumps (no branch switch).
  const Vec3<double> target(0.6, -0.5, 0.7);
  Vec3<double> prev = Vec3<double>::Zero();
  for (int k = 1; k <= 1000; ++k) {
    const Vec3<double> th = inverse_kinematics<double>(target * (k / 1000.0)).theta;
    EXPECT_LT((th - prev).cwiseAbs().maxCoeff(), 0.01);
    prev = th;
  }
}

TEST(Kinematics, RoundTripDouble10000Poses) {
  std::mt19937_64 rng(2);
  std::normal_distribution<double> noise(0.0, 0.05);
  int worst_iterations = 0;
  double worst_error = 0.0;
  for (int k = 0; k < 10000; ++k) {
    const Vec3<double> q = random_pose<double>(rng, 1.0);
    const IkResult<double> ik = inverse_kinematics(q);
    ASSERT_EQ(ik.status, KinStatus::kOk);
    // The firmware's guess is the previous cycle's pose: close, not exact.
    const Vec3<double> guess = q + Vec3<double>(noise(rng), noise(rng), noise(rng));
    const FkResult<double> fk = forward_kinematics(ik.theta, guess);
    ASSERT_EQ(fk.status, KinStatus::kOk) << q.transpose();
    worst_error = std::max(worst_error, (fk.q - q).cwiseAbs().maxCoeff());
    worst_iterations = std::max(worst_iterations, fk.iterations);
  }
  EXPECT_LT(worst_error, 1e-10);
  EXPECT_LE(worst_iterations, 8);
  RecordProperty("worst_error_rad", std::to_string(worst_error));
}

TEST(Kinematics, RoundTripFromHomeGuess) {
  std::mt19937_64 rng(3);
  for (int k = 0; k < 2000; ++k) {
    const Vec3<double> q = random_pose<double>(rng, 0.5);
    const FkResult<double> fk =
        forward_kinematics(inverse_kinematics(q).theta, Vec3<double>::Zero().eval());
    ASSERT_EQ(fk.status, KinStatus::kOk);
    EXPECT_LT((fk.q - q).cwiseAbs().maxCoeff(), 1e-10);
  }
}

TEST(Kinematics, RoundTripFloat) {
  std::mt19937_64 rng(4);
  std::normal_distribution<float> noise(0.0f, 0.05f);
  float worst = 0.0f;
  for (int k = 0; k < 10000; ++k) {
    const Vec3<float> q = random_pose<float>(rng, 1.0);
    const IkResult<float> ik = inverse_kinematics(q);
    ASSERT_EQ(ik.status, KinStatus::kOk);
    const Vec3<float> guess = q + Vec3<float>(noise(rng), noise(rng), noise(rng));
    const FkResult<float> fk = forward_kinematics(ik.theta, guess);
    ASSERT_EQ(fk.status, KinStatus::kOk) << q.transpose();
    worst = std::max(worst, (fk.q - q).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-4f);
}

// The forward kinematics' margins come from its last evaluation: in double at the root, the same
// numbers bit for bit as jacobians() evaluated there again (which the controller no longer calls);
// in float possibly one step (below step_tol) before the root, so the same to float's rounding.
template <typename S>
void expect_fk_margins_are_jacobians(S tol) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, 0.02);
  for (int k = 0; k < 2000; ++k) {
    const Vec3<S> q = random_pose<S>(rng, 1.0);
    const Vec3<S> theta = inverse_kinematics(q).theta;
    const Vec3<S> guess = q + Vec3<double>(noise(rng), noise(rng), noise(rng)).cast<S>();
    const FkResult<S> fk = forward_kinematics(theta, guess);
    ASSERT_EQ(fk.status, KinStatus::kOk);
    const Jacobians<S> j = jacobians(theta, fk.q);
    if (tol == S(0)) {
      EXPECT_EQ(fk.a_margin, j.a_margin);
      EXPECT_EQ(fk.b_margin, j.b_margin);
    } else {
      EXPECT_NEAR(fk.a_margin, j.a_margin, tol);
      EXPECT_NEAR(fk.b_margin, j.b_margin, tol);
    }
  }
}
TEST(Kinematics, ForwardKinematicsMarginsAreTheJacobiansAtTheRootDouble) {
  expect_fk_margins_are_jacobians<double>(0.0);
}
TEST(Kinematics, ForwardKinematicsMarginsAreTheJacobiansAtTheRootFloat) {
  expect_fk_margins_are_jacobians<float>(2e-5f);
}

TEST(Kinematics, MotorAxesAreTheSignedAxes) {
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(motor_axes<double>().col(i), motor_axis<double>(i));
    EXPECT_EQ(motor_axes<float>().col(i), motor_axis<float>(i));
  }
}

// The seed (PoseTrig) changes no bit of the forward kinematics: a chain of poses, each solved from
// the last root with and without it, in float (the MCU's cycle) and double; the seed is used
// (it holds the root's sines and cosines) in most steps.
template <typename S>
void check_seeded_forward_kinematics() {
  PoseTrig<S> seed;
  Vec3<S> q = Vec3<S>::Zero();
  int reused = 0;
  for (int k = 0; k < 2000; ++k) {
    const double t = 0.001 * k;
    const Vec3<double> target(0.3 * std::sin(2.1 * t), -0.25 * std::sin(1.3 * t + 0.4),
                              0.2 * std::cos(1.7 * t) - 0.2);
    const Vec3<S> theta = inverse_kinematics(target).theta.template cast<S>();
    reused += seed.holds(q) ? 1 : 0;
    const FkResult<S> plain = forward_kinematics(theta, q, 20);
    const FkResult<S> seeded = forward_kinematics(theta, q, 20, &seed);
    ASSERT_EQ(plain.status, seeded.status) << k;
    ASSERT_EQ(plain.iterations, seeded.iterations) << k;
    for (int i = 0; i < 3; ++i) ASSERT_EQ(plain.q(i), seeded.q(i)) << k;
    ASSERT_EQ(plain.a_margin, seeded.a_margin) << k;
    ASSERT_EQ(plain.b_margin, seeded.b_margin) << k;
    ASSERT_TRUE(seed.valid);
    const EulerTrig<S> at = euler_trig(seed.q);
    ASSERT_EQ(at.ca, seed.trig.ca);
    ASSERT_EQ(at.sb, seed.trig.sb);
    ASSERT_EQ(at.cg, seed.trig.cg);
    q = plain.q;
  }
  EXPECT_GT(reused, 1000);
}
TEST(Kinematics, SeededForwardKinematicsGivesTheSameBits) {
  check_seeded_forward_kinematics<float>();
  check_seeded_forward_kinematics<double>();
}

// The branch check by the sign of A_ii: a root on another branch (theta_i + pi for one chain)
// is refused in float too.
TEST(Kinematics, FloatForwardKinematicsRefusesAnotherBranch) {
  const Vec3<double> q(0.1, -0.05, 0.08);
  for (int i = 0; i < 3; ++i) {
    Vec3<float> theta = inverse_kinematics(q).theta.cast<float>();
    theta(i) += std::numbers::pi_v<float>;
    const FkResult<float> fk = forward_kinematics<float>(theta, q.cast<float>(), 20);
    EXPECT_EQ(fk.status, KinStatus::kOutOfReach) << i;
  }
  const FkResult<float> home =
      forward_kinematics<float>(inverse_kinematics(q).theta.cast<float>(), Vec3<float>::Zero(), 20);
  EXPECT_EQ(home.status, KinStatus::kOk);
}

// The float intermediate axes (sin_cos) against <cmath> in double.
TEST(Kinematics, FloatIntermediateAxesAgreeWithDouble) {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<float> u(-3.5f, 3.5f);
  float worst = 0.0f;
  for (int k = 0; k < 10000; ++k) {
    const Vec3<float> th(u(rng), u(rng), u(rng));
    worst = std::max(worst, static_cast<float>((intermediate_axes(th).cast<double>() -
                                                intermediate_axes(th.cast<double>().eval()))
                                                   .cwiseAbs()
                                                   .maxCoeff()));
  }
  EXPECT_LT(worst, 2.5e-7f);
}

TEST(Kinematics, InverseKinematicsReportsSingularAxis) {
  // beta = pi/2 turns S_3 = -R e_x onto -e_z = N_3: theta_3 is undetermined.
  const Vec3<double> q(0.0, std::numbers::pi / 2, 0.0);
  EXPECT_EQ(inverse_kinematics(q).status, KinStatus::kSingular);
  // gamma = pi/2 turns S_2 = R e_z onto -e_y, parallel to N_2.
  EXPECT_EQ(inverse_kinematics(Vec3<double>(0.0, 0.0, std::numbers::pi / 2)).status,
            KinStatus::kSingular);
  EXPECT_EQ(inverse_kinematics(Vec3<double>(0.1, 0.2, 0.3)).status, KinStatus::kOk);
}

TEST(Kinematics, NonFiniteInputIsOutOfReach) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(inverse_kinematics(Vec3<double>(nan, 0, 0)).status, KinStatus::kOutOfReach);
  EXPECT_EQ(forward_kinematics(Vec3<double>(0, nan, 0), Vec3<double>::Zero().eval()).status,
            KinStatus::kOutOfReach);
}

TEST(Kinematics, ForwardKinematicsRejectsARootOnAnotherBranch) {
  // theta_1 = pi reverses P_1; q = 0 still satisfies f = 0, but not on the home branch.
  const FkResult<double> fk =
      forward_kinematics(Vec3<double>(std::numbers::pi, 0.0, 0.0), Vec3<double>::Zero().eval());
  EXPECT_EQ(fk.status, KinStatus::kOutOfReach);
}

TEST(Kinematics, ForwardKinematicsReportsNoConvergence) {
  const Vec3<double> q(0.5, -0.4, 0.6);
  const Vec3<double> theta = inverse_kinematics(q).theta;
  const FkResult<double> fk = forward_kinematics(theta, Vec3<double>::Zero().eval(), 1);
  EXPECT_EQ(fk.status, KinStatus::kNoConvergence);
  EXPECT_EQ(fk.iterations, 1);
  EXPECT_EQ(forward_kinematics(theta, Vec3<double>::Zero().eval(), 0).status,
            KinStatus::kNoConvergence);
}

TEST(Kinematics, ForwardKinematicsReportsSingularB) {
  // At beta = pi/2 the Euler chart degenerates (det E = -cos beta = 0), so B = M E is singular
  // at the guess; with theta away from the root Newton must stop there, not divide by zero.
  const Vec3<double> guess(0.0, std::numbers::pi / 2, 0.0);
  const FkResult<double> fk = forward_kinematics(Vec3<double>(0.3, 0.2, 0.1), guess);
  EXPECT_EQ(fk.status, KinStatus::kSingular);
}

TEST(Kinematics, StatusNamesAreStable) {
  EXPECT_EQ(kin_status_name(KinStatus::kOk), "ok");
  EXPECT_EQ(kin_status_name(KinStatus::kSingular), "singular");
  EXPECT_EQ(kin_status_name(KinStatus::kOutOfReach), "out_of_reach");
  EXPECT_EQ(kin_status_name(KinStatus::kNoConvergence), "no_convergence");
}

}  // namespace
}  // namespace hip::model
