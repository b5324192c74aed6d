// tests/model/test_dynamics_model.cpp: the per-cycle form of the dynamics (dynamics_model.hpp:
// body-frame Euler equations with the per-parameter-set constants precomputed, and the fused
// inverse_dynamics(DynamicsModel, q, qdot, qddot)) against the base-frame body-by-body sum
// link_torques_reference and the separate kinematics calls, along the paper's trajectory (eq. 36)
// with a payload, off-centre masses and full inertia tensors. Agreement is to rounding.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "firmware/model/dynamics.hpp"
#include "firmware/model/dynamics_model.hpp"
#include "firmware/model/kinematics.hpp"
#include "model_test_fixtures.hpp"

namespace hip::model {
namespace {

using test::paper_trajectory;
using test::rich_parameters;

TEST(DynamicsModel, BodyFrameSumEqualsTheBaseFrameReference) {
  const Parameters<double> p = rich_parameters();
  const DynamicsModel<double> d = make_dynamics_model(p);
  double peak = 0.0, worst = 0.0;
  for (double t = 0.0; t <= 8.0; t += 0.01) {
    const test::TrajectorySample ts = paper_trajectory(t);
    const Vec3<double> theta = inverse_kinematics(ts.q).theta;
    const Vec3<double> td = theta_rate(theta, ts.q, ts.qdot);
    const Vec3<double> tdd = theta_accel(theta, ts.q, ts.qdot, ts.qddot);
    const ConstraintGradients<double> g = constraint_gradients(theta, ts.q);
    const Vec3<double> ref = link_torques_reference(p, g, td, tdd);
    peak = std::max(peak, ref.cwiseAbs().maxCoeff());
    worst = std::max(worst, (link_torques_from(d, g, td, tdd) - ref).cwiseAbs().maxCoeff());
    worst = std::max(worst, (link_torques(p, theta, ts.q, td, tdd) - ref).cwiseAbs().maxCoeff());
  }
  ASSERT_GT(peak, 0.0);
  EXPECT_LT(worst, 1e-13 * peak) << "worst " << worst << " of peak " << peak;
}

// IdParts leaves out fields, never changes the ones it fills in (the controller's desired state
// and its feedforward's lead sample), in float as on the MCU.
TEST(DynamicsModel, PartialInverseDynamicsGivesTheSameBits) {
  const DynamicsModel<float> d = make_dynamics_model(default_parameters<float>());
  for (double t = 0.0; t <= 8.0; t += 0.037) {
    const test::TrajectorySample ts = paper_trajectory(t);
    const Vec3<float> q = ts.q.cast<float>(), qd = ts.qdot.cast<float>(),
                      qdd = ts.qddot.cast<float>();
    const InverseDynamics<float> all = inverse_dynamics(d, q, qd, qdd);
    const InverseDynamics<float> rates =
        inverse_dynamics(d, q, qd, qdd, IdParts{true, false, false});
    const InverseDynamics<float> lead =
        inverse_dynamics(d, q, qd, qdd, IdParts{false, true, false});
    ASSERT_EQ(all.status, KinStatus::kOk);
    EXPECT_EQ(rates.theta, all.theta);
    EXPECT_EQ(rates.thetadot, all.thetadot);
    EXPECT_EQ(rates.thetaddot, all.thetaddot);
    EXPECT_EQ(rates.tau_motor, Vec3<float>::Zero());
    EXPECT_EQ(rates.jac.J, Mat3<float>::Zero());
    EXPECT_EQ(lead.thetadot, all.thetadot);
    EXPECT_EQ(lead.tau_link, all.tau_link);
    EXPECT_EQ(lead.tau_motor, all.tau_motor);
    EXPECT_EQ(lead.theta, Vec3<float>::Zero());
    EXPECT_EQ(lead.jac.a_margin, all.jac.a_margin);
    EXPECT_EQ(lead.jac.b_margin, all.jac.b_margin);
  }
}

TEST(DynamicsModel, FusedInverseDynamicsEqualsTheSeparateCalls) {
  Parameters<double> p = rich_parameters();
  for (std::size_t i = 0; i < 3; ++i) {  // a gear with losses and friction: the motor side too
    p.drive[i].gear_ratio = 3.0 + static_cast<double>(i);
    p.drive[i].gear_efficiency = 0.8;
    p.drive[i].rotor_inertia = 1e-5;
    p.drive[i].viscous = 1e-4;
    p.drive[i].coulomb = 2e-3;
  }
  const DynamicsModel<double> d = make_dynamics_model(p);
  for (double t = 0.0; t <= 8.0; t += 0.013) {
    const test::TrajectorySample ts = paper_trajectory(t);
    const InverseDynamics<double> id = inverse_dynamics(d, ts.q, ts.qdot, ts.qddot);
    ASSERT_EQ(id.status, KinStatus::kOk);
    const IkResult<double> ik = inverse_kinematics(ts.q);
    const Vec3<double> td = theta_rate(ik.theta, ts.q, ts.qdot);
    const Vec3<double> tdd = theta_accel(ik.theta, ts.q, ts.qdot, ts.qddot);
    const Jacobians<double> jac = jacobians(ik.theta, ts.q);
    EXPECT_EQ(id.theta, ik.theta);
    EXPECT_LT((id.thetadot - td).norm(), 1e-14 * (1.0 + td.norm()));
    EXPECT_LT((id.thetaddot - tdd).norm(), 1e-13 * (1.0 + tdd.norm()));
    EXPECT_LT((id.jac.J - jac.J).norm(), 1e-14 * jac.J.norm());
    // P_i from S_i's normalized components rather than sin/cos of theta_i: equal to rounding.
    EXPECT_LT((id.jac.A - jac.A).norm(), 1e-15);
    EXPECT_LT((id.jac.B - jac.B).norm(), 1e-15);
    EXPECT_NEAR(id.jac.a_margin, jac.a_margin, 1e-15);
    EXPECT_NEAR(id.jac.b_margin, jac.b_margin, 1e-15);
    const Vec3<double> tau_link = link_torques(p, ik.theta, ts.q, td, tdd);
    EXPECT_LT((id.tau_link - tau_link).norm(), 1e-13 * tau_link.norm());
    const Vec3<double> tau_motor = motor_torques(p, ik.theta, ts.q, td, tdd);
    EXPECT_LT((id.tau_motor - tau_motor).norm(), 1e-13 * tau_motor.norm());
    EXPECT_LT((motor_torques(d, ik.theta, ts.q, td, tdd) - tau_motor).norm(),
              1e-13 * tau_motor.norm());
  }
}

// The closed forms of inverse_dynamics.hpp off the workspace too: cos(beta) < 0 (P_3 and m_3 change
// sign, theta_3 from atan2) and |alpha| > pi (theta_3 wrapped by atan2, not -alpha).
TEST(DynamicsModel, FusedInverseDynamicsEqualsTheSeparateCallsOffTheHomeChart) {
  const Parameters<double> p = rich_parameters();
  const DynamicsModel<double> d = make_dynamics_model(p);
  const Vec3<double> qdot(0.7, -0.4, 0.9), qddot(-1.1, 0.6, 2.0);
  for (const Vec3<double>& q : {Vec3<double>(0.3, 2.6, 0.2), Vec3<double>(-0.4, -2.5, 0.3),
                                Vec3<double>(3.5, 0.2, -0.3), Vec3<double>(-3.4, 0.3, 0.25)}) {
    const InverseDynamics<double> id = inverse_dynamics(d, q, qdot, qddot);
    ASSERT_EQ(id.status, KinStatus::kOk) << q.transpose();
    const IkResult<double> ik = inverse_kinematics(q);
    EXPECT_EQ(id.theta, ik.theta);
    EXPECT_LT(std::abs(std::remainder(ik.theta(2) + q(0), std::numbers::pi)), 1e-12);
    const Vec3<double> td = theta_rate(ik.theta, q, qdot);
    const Vec3<double> tdd = theta_accel(ik.theta, q, qdot, qddot);
    const Jacobians<double> jac = jacobians(ik.theta, q);
    EXPECT_LT((id.thetadot - td).norm(), 1e-13 * (1.0 + td.norm())) << q.transpose();
    EXPECT_LT((id.thetaddot - tdd).norm(), 1e-12 * (1.0 + tdd.norm())) << q.transpose();
    EXPECT_LT((id.jac.J - jac.J).norm(), 1e-13 * jac.J.norm()) << q.transpose();
    EXPECT_LT((id.jac.A - jac.A).norm(), 1e-14) << q.transpose();
    EXPECT_LT((id.jac.B - jac.B).norm(), 1e-14) << q.transpose();
    const Vec3<double> tau_link = link_torques(p, ik.theta, q, td, tdd);
    EXPECT_LT((id.tau_link - tau_link).norm(), 1e-12 * tau_link.norm()) << q.transpose();
  }
}

TEST(DynamicsModel, FusedInverseDynamicsReportsSingularAndNonFinitePoses) {
  const DynamicsModel<double> d = make_dynamics_model(rich_parameters());
  const Vec3<double> z = Vec3<double>::Zero();
  EXPECT_EQ(inverse_dynamics(d, Vec3<double>(0, std::numbers::pi / 2, 0), z, z).status,
            KinStatus::kSingular);
  EXPECT_EQ(inverse_dynamics(d, Vec3<double>(0, std::nan(""), 0), z, z).status,
            KinStatus::kOutOfReach);
  const InverseDynamics<double> home = inverse_dynamics(d, z, z, z);
  EXPECT_EQ(home.status, KinStatus::kOk);
  EXPECT_EQ(home.theta, z);
}

TEST(DynamicsModel, FloatFusedPathAgreesWithDouble) {
  const Parameters<double> pd = rich_parameters();
  Parameters<float> pf = default_parameters<float>();
  for (std::size_t i = 0; i < 3; ++i) {
    pf.proximal[i] = {float(pd.proximal[i].mass), pd.proximal[i].com.cast<float>(),
                      pd.proximal[i].inertia.cast<float>()};
    pf.distal[i] = {float(pd.distal[i].mass), pd.distal[i].com.cast<float>(),
                    pd.distal[i].inertia.cast<float>()};
  }
  pf.platform = {float(pd.platform.mass), pd.platform.com.cast<float>(),
                 pd.platform.inertia.cast<float>()};
  pf.payload = {float(pd.payload.mass), pd.payload.com.cast<float>(),
                pd.payload.inertia.cast<float>()};
  pf.gravity = pd.gravity.cast<float>();
  const DynamicsModel<double> dd = make_dynamics_model(pd);
  const DynamicsModel<float> df = make_dynamics_model(pf);
  for (double t = 0.0; t <= 8.0; t += 0.29) {
    const test::TrajectorySample ts = paper_trajectory(t);
    const auto a = inverse_dynamics(dd, ts.q, ts.qdot, ts.qddot);
    const auto b =
        inverse_dynamics(df, Vec3<float>(ts.q.cast<float>()), Vec3<float>(ts.qdot.cast<float>()),
                         Vec3<float>(ts.qddot.cast<float>()));
    ASSERT_EQ(b.status, KinStatus::kOk);
    EXPECT_LT((b.theta.cast<double>() - a.theta).norm(), 1e-5);
    EXPECT_LT((b.tau_link.cast<double>() - a.tau_link).norm(), 1e-4 * a.tau_link.norm());
  }
}

}  // namespace
}  // namespace hip::model
