// tests/model/test_body_frames.cpp: the body frames of firmware/model are the paper's eq. 2
// frames (proximal i [N_i, P_i, N_i x P_i] with N_3 = +e_z), and its torques are those of the
// independent eq. 2 reference (tests/common/eq2_reference.hpp) with centres of mass off every
// body's plane, full inertia tensors and gravity tilted off -z, at random poses, rates and
// accelerations: the base-frame body sum, the per-cycle body-frame form and the fused evaluation.
#include <gtest/gtest.h>

#include <cstdio>

#include "firmware/model/body_frames.hpp"
#include "firmware/model/body_motion.hpp"
#include "firmware/model/dynamics.hpp"
#include "firmware/model/inverse_dynamics.hpp"
#include "tests/common/eq2_reference.hpp"

namespace hip::model {
namespace {

using Eigen::Vector3d;

TEST(BodyFrames, ProximalFramesAreEq2sWithNThreePlusEz) {
  EXPECT_EQ(frame_axis<double>(2), Vector3d::UnitZ());
  EXPECT_EQ(motor_axis<double>(2), -Vector3d::UnitZ());
  const Parameters<double> p = test::eq2_check_parameters();
  double worst = 0.0;
  for (const test::Eq2State& s : test::eq2_random_states(200)) {
    const test::Eq2Solution ref = test::eq2_inverse_dynamics(p, s.q, s.qdot, s.qddot);
    const BodyMotions<double> bm = body_motions(ref.theta, s.q, ref.thetadot);
    for (int b = 0; b < kBodyCount; ++b) {
      worst = std::max(worst, (bm.body[static_cast<std::size_t>(b)].rotation -
                               ref.frame[static_cast<std::size_t>(b)])
                                  .cwiseAbs()
                                  .maxCoeff());
    }
  }
  EXPECT_LT(worst, 1e-15);
}

TEST(BodyFrames, TorquesMatchTheEq2ReferenceWithOffPlaneMassesAndTiltedGravity) {
  const Parameters<double> p = test::eq2_check_parameters();
  const DynamicsModel<double> d = make_dynamics_model(p);
  double peak = 0.0, err_sum = 0.0, err_cycle = 0.0, err_fused = 0.0, err_rates = 0.0;
  for (const test::Eq2State& s : test::eq2_random_states(2000)) {
    const test::Eq2Solution ref = test::eq2_inverse_dynamics(p, s.q, s.qdot, s.qddot);
    const ConstraintGradients<double> g = constraint_gradients(ref.theta, s.q);
    const Vector3d sum = link_torques_reference(p, g, ref.thetadot, ref.thetaddot);
    const Vector3d cycle = link_torques_from(d, g, ref.thetadot, ref.thetaddot);
    const InverseDynamics<double> fused = inverse_dynamics(d, s.q, s.qdot, s.qddot);
    ASSERT_EQ(fused.status, KinStatus::kOk);
    peak = std::max(peak, ref.tau.cwiseAbs().maxCoeff());
    err_sum = std::max(err_sum, (sum - ref.tau).cwiseAbs().maxCoeff());
    err_cycle = std::max(err_cycle, (cycle - ref.tau).cwiseAbs().maxCoeff());
    err_fused = std::max(err_fused, (fused.tau_link - ref.tau).cwiseAbs().maxCoeff());
    err_rates = std::max({err_rates, (fused.theta - ref.theta).cwiseAbs().maxCoeff(),
                          (fused.thetadot - ref.thetadot).cwiseAbs().maxCoeff() / 10.0,
                          (fused.thetaddot - ref.thetaddot).cwiseAbs().maxCoeff() / 100.0});
  }
  std::printf(
      "[eq2] 2000 random states: peak |tau| %.4e N m; max error relative to peak: body sum "
      "%.3e, body-frame form %.3e, fused %.3e; motor rates %.3e\n",
      peak, err_sum / peak, err_cycle / peak, err_fused / peak, err_rates);
  EXPECT_GT(peak, 0.45);
  EXPECT_LT(err_rates, 2e-15);
  EXPECT_LT(err_sum, 2e-15 * peak);
  EXPECT_LT(err_cycle, 2e-15 * peak);
  EXPECT_LT(err_fused, 2e-15 * peak);
}

}  // namespace
}  // namespace hip::model
