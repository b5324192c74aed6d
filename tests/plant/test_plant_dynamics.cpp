// tests/plant/test_plant_dynamics.cpp: the Simbody mechanism against physics and against an exact
// minimal-coordinate integration of firmware/model's dynamics:
//   passive: friction and gravity off, energy drift < 1e-4 relative over 10 s, loops < 1e-6 rad;
//   released from rest with gravity and a payload: motor angles within 1e-4 rad for 0.5 s;
//   the model's inverse-dynamics torques fed open loop track eq. 36 within 1e-3 rad for 1 s;
//   statics: the torques that hold a pose equal the model's gravity term within 0.5 %.
#include <gtest/gtest.h>

#include <cmath>

#include "firmware/model/default_parameters.hpp"
#include "firmware/model/dynamics.hpp"
#include "firmware/model/kinematics.hpp"
#include "sim/plant/plant.hpp"
#include "tests/plant/plant_reference.hpp"

namespace hip::sim {
namespace {

using test::Vec3;

PlantOptions rigid_options(double mechanics_interval) {
  PlantOptions o;
  o.friction = false;
  o.mechanics_interval = mechanics_interval;
  return o;
}

// Passive motion: no gravity, no friction, unpowered motors; total mechanical energy is
// conserved and the loops stay closed. dt = 1 ms exchange steps (no torques to exchange).
void check_passive(double duration) {
  const model::Parameters<double> p = model::leg_payload_parameters<double>();
  PlantOptions o = rigid_options(1e-3);
  o.gravity = false;
  Plant plant(p, o);
  // Slow enough to stay inside the workspace for the whole run (free motion would otherwise
  // drift into the mechanism's singular configurations, which the real joint never visits).
  plant.reset(Vec3(0.1, 0.2, -0.1), Vec3(0.08, -0.05, 0.06));
  const double e0 = plant.energy().kinetic;
  ASSERT_GT(e0, 1e-6);
  double drift = 0.0, loop = plant.loop_closure_error(), travel = 0.0;
  const int steps = static_cast<int>(std::lround(duration / 1e-3));
  for (int k = 0; k < steps; ++k) {
    plant.step_torque(1e-3, Vec3::Zero());
    const PlantEnergy e = plant.energy();
    drift = std::max(drift, std::abs(e.kinetic + e.potential - e0) / e0);
    loop = std::max(loop, plant.loop_closure_error());
    travel = std::max(travel, (plant.q() - Vec3(0.1, 0.2, -0.1)).cwiseAbs().maxCoeff());
  }
  std::printf(
      "passive %.0f s: energy drift %.3e relative, loop closure %.3e rad, travel %.2f rad\n",
      duration, drift, loop, travel);
  EXPECT_GT(travel, 0.2);  // it really moved
  EXPECT_LT(drift, 1e-4);
  EXPECT_LT(loop, 1e-6);
}

TEST(PlantDynamics, PassiveEnergyAndLoopClosure10s) { check_passive(10.0); }

// Released from rest with gravity and the leg payload (12:1 gearheads, rotors reflected).
void check_released(double mechanics_interval,
                    MechanismIntegrator integrator = PlantOptions{}.integrator) {
  const model::Parameters<double> p =
      test::without_friction(model::leg_payload_parameters<double>());
  PlantOptions o = rigid_options(mechanics_interval);
  o.integrator = integrator;
  Plant plant(p, o);
  const Vec3 q0(0.3, 0.25, -0.2);
  plant.reset(q0);
  test::ReferenceState ref;
  ref.theta = model::inverse_kinematics(q0).theta;
  ref.q = q0;
  const auto no_torque = [](double, const Vec3&, const Vec3&) { return Vec3::Zero().eval(); };
  const double dt = 1e-4;
  double worst = 0.0;
  const Vec3 theta_start = plant.theta();
  for (int k = 0; k < 5000; ++k) {
    plant.step_torque(dt, Vec3::Zero());
    test::reference_step(p, ref, k * dt, dt, no_torque);
    if ((k + 1) % 10 == 0)
      worst = std::max(worst, (plant.theta() - ref.theta).cwiseAbs().maxCoeff());
  }
  std::printf(
      "released from rest (interval %.1e s, integrator %d): max |theta - reference| = %.3e rad, "
      "moved %.3f rad\n",
      mechanics_interval, static_cast<int>(integrator), worst,
      (plant.theta() - theta_start).cwiseAbs().maxCoeff());
  EXPECT_GT((plant.theta() - theta_start).cwiseAbs().maxCoeff(), 0.05);  // it fell
  EXPECT_LT(worst, 1e-4);
  EXPECT_LT(plant.loop_closure_error(), 1e-6);
}

TEST(PlantDynamics, ReleasedFromRestFollowsExactReference) { check_released(1e-3); }
TEST(PlantDynamics, ReleasedFromRestFollowsExactReferenceEveryStep) { check_released(1e-4); }
// The other integrators the options offer (mechanism.hpp) stay exact too.
TEST(PlantDynamics, ReleasedFromRestFollowsExactReferenceRk4Constrained) {
  check_released(1e-3, MechanismIntegrator::rk4);
}
TEST(PlantDynamics, ReleasedFromRestFollowsExactReferenceMerson) {
  check_released(1e-3, MechanismIntegrator::merson);
}
TEST(PlantDynamics, ReleasedFromRestFollowsExactReferenceSimbodyRk3) {
  check_released(1e-3, MechanismIntegrator::simbody_rk3_fixed);
}

// The reference integration itself is converged: halving its step changes nothing that matters.
TEST(PlantDynamics, ReferenceIntegrationIsConverged) {
  const model::Parameters<double> p =
      test::without_friction(model::leg_payload_parameters<double>());
  const Vec3 q0(0.3, 0.25, -0.2);
  const auto no_torque = [](double, const Vec3&, const Vec3&) { return Vec3::Zero().eval(); };
  test::ReferenceState a, b;
  a.theta = b.theta = model::inverse_kinematics(q0).theta;
  a.q = b.q = q0;
  for (int k = 0; k < 2500; ++k) test::reference_step(p, a, k * 2e-4, 2e-4, no_torque);
  for (int k = 0; k < 5000; ++k) test::reference_step(p, b, k * 1e-4, 1e-4, no_torque);
  EXPECT_LT((a.theta - b.theta).cwiseAbs().maxCoeff(), 1e-8);
}

// The model's exact inverse dynamics along eq. 36, fed open loop as motor shaft torques.
TEST(PlantDynamics, OpenLoopInverseDynamicsTracksPaperTrajectory) {
  const model::Parameters<double> p = test::without_friction(model::default_parameters<double>());
  Plant plant(p, rigid_options(1e-3));
  const test::TrajectorySample s0 = test::paper_trajectory(0.0);
  plant.reset(s0.q, s0.qdot);
  ASSERT_LT((plant.theta() - s0.theta).cwiseAbs().maxCoeff(), 1e-12);
  ASSERT_LT((plant.theta_dot() - s0.theta_dot).cwiseAbs().maxCoeff(), 1e-9);
  const double dt = 1e-4;
  double worst = 0.0, peak_torque = 0.0;
  for (int k = 0; k < 10000; ++k) {
    // Sampled at the middle of the step: the held torque then carries the step's impulse to
    // O(dt^3).
    const test::TrajectorySample s = test::paper_trajectory((k + 0.5) * dt);
    const Vec3 tau = model::motor_torques(p, s.theta, s.q, s.theta_dot, s.theta_ddot);
    peak_torque = std::max(peak_torque, tau.cwiseAbs().maxCoeff());
    plant.step_torque(dt, tau);
    if ((k + 1) % 10 == 0) {
      const test::TrajectorySample want = test::paper_trajectory((k + 1) * dt);
      worst = std::max(worst, (plant.theta() - want.theta).cwiseAbs().maxCoeff());
    }
  }
  std::printf(
      "open loop along eq. 36: max tracking error %.3e rad over 1 s (peak torque %.2f N mm)\n",
      worst, peak_torque * 1e3);
  EXPECT_LT(worst, 1e-3);
}

// Holding torques from the plant: accelerations are affine in the motor torques at a fixed state,
// so three unit probes give the map and one solve the torques that make thetaddot = 0.
Vec3 holding_motor_torques(const Mechanism& m) {
  const Vec3 a0 = m.accelerations(Vec3::Zero());
  Eigen::Matrix3d b;
  for (int i = 0; i < 3; ++i) b.col(i) = m.accelerations(Vec3::Unit(i)) - a0;
  return -b.partialPivLu().solve(a0);
}

TEST(PlantDynamics, StaticHoldingTorquesEqualModelGravity) {
  const model::Parameters<double> p = model::leg_payload_parameters<double>();
  Plant plant(p, rigid_options(1e-3));
  for (const Vec3& q :
       {Vec3(0.0, 0.0, 0.0), Vec3(0.3, 0.25, -0.2), Vec3(-0.4, 0.1, 0.5), Vec3(0.2, -0.5, -0.3)}) {
    plant.reset(q);
    const Vec3 motor = holding_motor_torques(plant.mechanism());
    // At standstill the gear passes torque without loss (plant.hpp): link torque N tau_motor.
    Vec3 held;
    for (int i = 0; i < 3; ++i)
      held(i) = p.drive[static_cast<std::size_t>(i)].gear_ratio * motor(i);
    const Vec3 model_g = model::gravity_torques(p, plant.theta(), q);
    const double scale = model_g.cwiseAbs().maxCoeff();
    ASSERT_GT(scale, 0.05);
    std::printf(
        "statics at q = (%.2f, %.2f, %.2f): plant %.6f %.6f %.6f, model %.6f %.6f %.6f N m, "
        "max difference %.2e of the largest\n",
        q(0), q(1), q(2), held(0), held(1), held(2), model_g(0), model_g(1), model_g(2),
        (held - model_g).cwiseAbs().maxCoeff() / scale);
    EXPECT_LT((held - model_g).cwiseAbs().maxCoeff(), 0.005 * scale)
        << "q = " << q.transpose() << " plant " << held.transpose() << " model "
        << model_g.transpose();
    // And they do hold it still.
    const Vec3 theta0 = plant.theta();
    for (int k = 0; k < 100; ++k) plant.step_torque(1e-3, motor);
    EXPECT_LT((plant.theta() - theta0).cwiseAbs().maxCoeff(), 1e-6) << "q = " << q.transpose();
  }
}

}  // namespace
}  // namespace hip::sim
