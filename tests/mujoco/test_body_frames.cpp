// tests/mujoco/test_body_frames.cpp: the MuJoCo model reads the parameters in the paper's eq. 2
// body frames (proximal i [N_i, P_i, N_i x P_i] with N_3 = +e_z): its closed-loop inverse dynamics
// against the independent eq. 2 reference (tests/common/eq2_reference.hpp) and against
// firmware/model, with centres of mass off every body's plane, full inertia tensors and gravity
// tilted off -z, at random poses, rates and accelerations.
#include <gtest/gtest.h>

#include <cstdio>

#include "firmware/model/dynamics.hpp"
#include "sim/mujoco/closed_loop_inverse_dynamics.hpp"
#include "tests/common/eq2_reference.hpp"

namespace hip {
namespace {

TEST(MujocoBodyFrames, TorquesMatchTheEq2ReferenceWithOffPlaneMassesAndTiltedGravity) {
  const model::Parameters<double> p = test::eq2_check_parameters();
  sim::MjcfOptions options;
  options.inertia = sim::InertiaForm::kPrincipalAxes;  // round-off only (mechanism_mjcf.hpp)
  sim::ClosedLoopInverseDynamics id(p, options);
  test::Eq2Agreement a;
  for (const test::Eq2State& s : test::eq2_random_states(1000)) {
    const test::Eq2Solution ref = test::eq2_inverse_dynamics(p, s.q, s.qdot, s.qddot);
    a.add(ref.tau, id.torques(ref.theta, s.q, ref.thetadot, ref.thetaddot),
          model::link_torques(p, ref.theta, s.q, ref.thetadot, ref.thetaddot));
  }
  std::printf(
      "[mujoco eq2] 1000 random states: peak |tau| %.4e N m; |tau_mujoco - tau_eq2| %.3e, "
      "|tau_mujoco - tau_model| %.3e of peak\n",
      a.peak, a.to_reference / a.peak, a.to_model / a.peak);
  EXPECT_GT(a.peak, 0.4);
  EXPECT_LT(a.to_reference, 4e-15 * a.peak);
  EXPECT_LT(a.to_model, 4e-15 * a.peak);
}

}  // namespace
}  // namespace hip
