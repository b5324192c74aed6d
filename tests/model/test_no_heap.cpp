// tests/model/test_no_heap.cpp: the firmware-side model (everything but the TOML loader and the
// host-only workspace map) runs in float, as on the Cortex-M4F, without touching the heap:
// Eigen's runtime malloc guard aborts on any allocation inside the guarded region. The guard is
// an eigen_assert, so assertions are switched on in this file even in Release builds.
#undef NDEBUG
#define EIGEN_RUNTIME_NO_MALLOC
#include <gtest/gtest.h>

#include "firmware/model/default_parameters.hpp"
#include "firmware/model/dynamics.hpp"
#include "firmware/model/workspace.hpp"

namespace hip::model {
namespace {

TEST(NoHeap, FloatModelCycleAllocatesNothing) {
  const Parameters<float> p = leg_payload_parameters<float>();
  const Vec3<float> q(0.2f, -0.3f, 0.25f), qd(0.5f, -0.4f, 0.3f), qdd(1.0f, 2.0f, -1.5f);
  Eigen::internal::set_is_malloc_allowed(false);
  const IkResult<float> ik = inverse_kinematics(q);
  const FkResult<float> fk =
      forward_kinematics(ik.theta, Vec3<float>(q + Vec3<float>::Constant(0.01f)));
  const Jacobians<float> j = jacobians(ik.theta, q);
  const Vec3<float> td = theta_rate(ik.theta, q, qd);
  const Vec3<float> tdd = theta_accel(ik.theta, q, qd, qdd);
  const Vec3<float> qdd_back = q_accel(ik.theta, q, td, tdd);
  const Vec3<float> tau = link_torques(p, ik.theta, q, td, tdd);
  const Vec3<float> tm = motor_torques(p, ik.theta, q, td, tdd);
  const Vec3<float> acc = forward_dynamics(p, ik.theta, q, td, tau);
  const QSpaceDynamics<float> qs = qspace_dynamics(p, ik.theta, q, qd);
  const float margin = singularity_margin(q);
  const bool inside = within_limits(q);
  const float e = kinetic_energy(p, ik.theta, q, td) + potential_energy(p, ik.theta, q);
  const Mat3<float> mr = mass_matrix_with_rotors(p, ik.theta, q);
  Eigen::internal::set_is_malloc_allowed(true);

  EXPECT_EQ(ik.status, KinStatus::kOk);
  EXPECT_EQ(fk.status, KinStatus::kOk);
  EXPECT_LT((fk.q - q).cwiseAbs().maxCoeff(), 1e-5f);
  EXPECT_GT(j.a_margin, 0.5f);
  EXPECT_LT((qdd_back - qdd).norm(), 1e-3f);
  EXPECT_LT((acc - tdd).norm(), 1e-2f * tdd.norm());
  EXPECT_LT((j.J.transpose() * (qs.H * qdd + qs.C * qd + qs.G) - tau).norm(), 1e-3f * tau.norm());
  EXPECT_TRUE(tm.allFinite());
  EXPECT_GT(margin, 0.5f);
  EXPECT_TRUE(inside);
  EXPECT_TRUE(std::isfinite(e));
  EXPECT_GT(mr(0, 0), 0.0f);
}

}  // namespace
}  // namespace hip::model
