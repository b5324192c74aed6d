// tests/plant/test_plant_body_frames.cpp: the Simbody plant reads the parameters in the paper's
// eq. 2 body frames (proximal i [N_i, P_i, N_i x P_i] with N_3 = +e_z): the motor torques that give
// its constrained dynamics a state's accelerations, against the independent eq. 2 reference
// (tests/common/eq2_reference.hpp) and against firmware/model, with centres of mass off every
// body's plane, full inertia tensors and gravity tilted off -z, at random poses, rates and
// accelerations.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cstdio>

#include "firmware/model/dynamics.hpp"
#include "sim/plant/mechanism.hpp"
#include "tests/common/eq2_reference.hpp"

namespace hip::sim {
namespace {

using Eigen::Vector3d;

// The torques that make the mechanism accelerate at thetaddot in its current state: its
// accelerations are affine in the torques (ideal drives: no loss, no friction).
Vector3d torques_for(const Mechanism& m, const Vector3d& thetaddot) {
  const Vector3d a0 = m.accelerations(Vector3d::Zero());
  Eigen::Matrix3d b;
  for (int i = 0; i < 3; ++i) b.col(i) = m.accelerations(Vector3d::Unit(i)) - a0;
  return b.partialPivLu().solve(thetaddot - a0);
}

TEST(PlantBodyFrames, TorquesMatchTheEq2ReferenceWithOffPlaneMassesAndTiltedGravity) {
  const model::Parameters<double> p = hip::test::eq2_check_parameters();
  Mechanism m(p, MechanismOptions{});
  hip::test::Eq2Agreement a;
  double err_state = 0.0;
  for (const hip::test::Eq2State& s : hip::test::eq2_random_states(1000)) {
    const hip::test::Eq2Solution ref = hip::test::eq2_inverse_dynamics(p, s.q, s.qdot, s.qddot);
    m.set_pose(s.q, s.qdot);
    err_state = std::max({err_state, (m.theta() - ref.theta).cwiseAbs().maxCoeff(),
                          (m.theta_dot() - ref.thetadot).cwiseAbs().maxCoeff()});
    a.add(ref.tau, torques_for(m, ref.thetaddot),
          model::link_torques(p, ref.theta, s.q, ref.thetadot, ref.thetaddot));
  }
  std::printf(
      "[plant eq2] 1000 random states: peak |tau| %.4e N m; |tau_simbody - tau_eq2| %.3e, "
      "|tau_simbody - tau_model| %.3e of peak; pose and rates %.3e\n",
      a.peak, a.to_reference / a.peak, a.to_model / a.peak, err_state);
  EXPECT_GT(a.peak, 0.4);
  EXPECT_LT(err_state, 5e-15);
  EXPECT_LT(a.to_reference, 8e-15 * a.peak);
  EXPECT_LT(a.to_model, 8e-15 * a.peak);
}

}  // namespace
}  // namespace hip::sim
