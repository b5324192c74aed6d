// tests/mujoco/test_inverse_dynamics.cpp: the third independent check of the dynamics:
// actuator torques from MuJoCo's open-tree inverse dynamics projected onto the closed loop's free
// motions (sim/mujoco/closed_loop_inverse_dynamics.hpp) against firmware/model's link_torques,
// along the paper's trajectory (eq. 36, 0..8 s) and at random states, with off-centre masses, full
// inertia tensors and a payload, and with the default parameters. Requirement: agreement to 1e-6
// of the peak torque; the figures reached are printed.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "firmware/model/default_parameters.hpp"
#include "firmware/model/dynamics.hpp"
#include "firmware/model/jacobian.hpp"
#include "firmware/model/kinematics.hpp"
#include "sim/mujoco/closed_loop_inverse_dynamics.hpp"
#include "tests/mujoco/test_parameters.hpp"

namespace hip {
namespace {

using Eigen::Vector3d;
constexpr double kPi = std::numbers::pi;

struct Sample {
  Vector3d theta, q, thetadot, thetaddot;
};

// Paper eq. 36 and its exact derivatives, mapped to the motors by the model's kinematics.
Sample paper_sample(double t) {
  Vector3d q(-std::sin(2 * t + kPi) / 2, std::sin(2 * t + kPi / 2) / 2, -std::sin(2 * t + kPi) / 2);
  Vector3d qd(-std::cos(2 * t + kPi), std::cos(2 * t + kPi / 2), -std::cos(2 * t + kPi));
  Vector3d qdd(2 * std::sin(2 * t + kPi), -2 * std::sin(2 * t + kPi / 2),
               2 * std::sin(2 * t + kPi));
  Sample s;
  s.q = q;
  const model::IkResult<double> ik = model::inverse_kinematics(q);
  EXPECT_EQ(ik.status, model::KinStatus::kOk) << "t = " << t;
  s.theta = ik.theta;
  s.thetadot = model::theta_rate(s.theta, q, qd);
  s.thetaddot = model::theta_accel(s.theta, q, qd, qdd);
  return s;
}

std::vector<Sample> paper_trajectory() {
  std::vector<Sample> out;
  for (int k = 0; k <= 800; ++k) out.push_back(paper_sample(0.01 * k));  // 0..8 s, 10 ms
  return out;
}

std::vector<Sample> random_states(int n) {
  std::mt19937_64 rng(4242);
  std::uniform_real_distribution<double> pose(-0.7, 0.7), rate(-3.0, 3.0);
  std::vector<Sample> out;
  for (int k = 0; k < n; ++k) {
    Sample s;
    s.q = Vector3d(pose(rng), pose(rng), pose(rng));
    s.theta = model::inverse_kinematics(s.q).theta;
    s.thetadot = Vector3d(rate(rng), rate(rng), rate(rng));
    s.thetaddot = Vector3d(rate(rng), rate(rng), rate(rng)) * 5.0;
    out.push_back(s);
  }
  return out;
}

struct Agreement {
  double peak = 0.0;       // max |tau_model|, N m
  double max_error = 0.0;  // max |tau_mujoco - tau_model|, N m
  double worst_closure = 0.0;
  double relative() const { return max_error / peak; }
};

Agreement compare(const model::Parameters<double>& p, const std::vector<Sample>& samples,
                  sim::TreeForces forces = sim::TreeForces::kRne,
                  sim::InertiaForm form = sim::InertiaForm::kFullInertia) {
  sim::MjcfOptions options;
  options.inertia = form;
  sim::ClosedLoopInverseDynamics id(p, options);
  Agreement a;
  for (const Sample& s : samples) {
    const Vector3d model_tau = model::link_torques(p, s.theta, s.q, s.thetadot, s.thetaddot);
    const Vector3d mj_tau = id.torques(s.theta, s.q, s.thetadot, s.thetaddot, forces);
    a.peak = std::max(a.peak, model_tau.cwiseAbs().maxCoeff());
    a.max_error = std::max(a.max_error, (mj_tau - model_tau).cwiseAbs().maxCoeff());
    a.worst_closure =
        std::max({a.worst_closure, id.state().closure_residual, id.state().orientation_residual});
  }
  return a;
}

void report(const char* what, const Agreement& a) {
  std::printf(
      "[mujoco] %s: peak |tau| = %.6e N m, max |tau_mujoco - tau_model| = %.3e N m, "
      "relative to peak = %.3e, closure residual <= %.1e\n",
      what, a.peak, a.max_error, a.relative(), a.worst_closure);
}

TEST(MujocoInverseDynamics, PaperTrajectoryOffCentreMassesAndPayload) {
  const Agreement a = compare(test::off_centre_parameters(), paper_trajectory());
  report("eq. 36, off-centre masses, full tensors, payload", a);
  EXPECT_GT(a.peak, 1.0);  // the payload makes the torques large: the test is not vacuous
  EXPECT_LT(a.worst_closure, 1e-14);
  EXPECT_LT(a.relative(), 1e-6);
  // With the tensors diagonalized exactly (not by MuJoCo's compiler) only round-off is left.
  const Agreement exact = compare(test::off_centre_parameters(), paper_trajectory(),
                                  sim::TreeForces::kRne, sim::InertiaForm::kPrincipalAxes);
  report("eq. 36, off-centre masses, payload, principal-axes inertia", exact);
  EXPECT_LT(exact.relative(), 1e-12);
}

TEST(MujocoInverseDynamics, PaperTrajectoryDefaultParameters) {
  const Agreement a = compare(model::default_parameters<double>(), paper_trajectory());
  report("eq. 36, default parameters", a);
  EXPECT_GT(a.peak, 0.0);
  EXPECT_LT(a.relative(), 1e-6);
  const Agreement b = compare(model::leg_payload_parameters<double>(), paper_trajectory());
  report("eq. 36, leg_payload_parameters (2 kg leg)", b);
  EXPECT_LT(b.relative(), 1e-6);
}

TEST(MujocoInverseDynamics, RandomStatesOffCentreMassesAndPayload) {
  const Agreement a = compare(test::off_centre_parameters(), random_states(500));
  report("500 random states, off-centre masses, payload", a);
  EXPECT_LT(a.relative(), 1e-6);
  const Agreement exact = compare(test::off_centre_parameters(), random_states(500),
                                  sim::TreeForces::kRne, sim::InertiaForm::kPrincipalAxes);
  report("500 random states, principal-axes inertia", exact);
  EXPECT_LT(exact.relative(), 1e-12);
}

// mj_inverse (constraint solver disabled) gives the same open-tree forces as mj_rne.
TEST(MujocoInverseDynamics, MjInverseAndMjRneAgree) {
  const model::Parameters<double> p = test::off_centre_parameters();
  const Agreement rne = compare(p, paper_trajectory(), sim::TreeForces::kRne);
  const Agreement inv = compare(p, paper_trajectory(), sim::TreeForces::kInverse);
  report("eq. 36 via mj_inverse", inv);
  EXPECT_LT(inv.relative(), 1e-6);
  EXPECT_NEAR(inv.max_error, rne.max_error, 1e-12 * rne.peak);
}

// The reflected rotor inertia as MuJoCo joint armature equals the model's motor-side torque
// times the gear ratio (efficiency 1, friction off), and MuJoCo sees a changed payload: the
// comparison is sensitive to the parameters, not just self-consistent.
TEST(MujocoInverseDynamics, RotorArmatureAndSensitivity) {
  model::Parameters<double> p = test::off_centre_parameters();
  for (int i = 0; i < 3; ++i) {
    p.drive[i].rotor_inertia = 1e-5 * (1 + i);
    p.drive[i].gear_ratio = 3.0 + i;
    p.drive[i].gear_efficiency = 1.0;
    p.drive[i].viscous = 0.0;
    p.drive[i].coulomb = 0.0;
  }
  sim::MjcfOptions with_rotors;
  with_rotors.rotor_armature = true;
  sim::ClosedLoopInverseDynamics id(p, with_rotors);
  double peak = 0.0, err = 0.0;
  for (const Sample& s : paper_trajectory()) {
    const Vector3d motor = model::motor_torques(p, s.theta, s.q, s.thetadot, s.thetaddot);
    Vector3d link_side;
    for (int i = 0; i < 3; ++i) link_side(i) = motor(i) * p.drive[i].gear_ratio;
    for (sim::TreeForces f : {sim::TreeForces::kRne, sim::TreeForces::kInverse}) {
      const Vector3d mj = id.torques(s.theta, s.q, s.thetadot, s.thetaddot, f);
      err = std::max(err, (mj - link_side).cwiseAbs().maxCoeff());
    }
    peak = std::max(peak, link_side.cwiseAbs().maxCoeff());
  }
  std::printf("[mujoco] eq. 36 with rotor armature: relative error %.3e\n", err / peak);
  EXPECT_LT(err / peak, 1e-6);

  model::Parameters<double> moved = test::off_centre_parameters();
  moved.payload.com(0) += 0.01;  // 1 cm
  sim::ClosedLoopInverseDynamics other(moved);
  const model::Parameters<double> orig = test::off_centre_parameters();
  double diff = 0.0, ref_peak = 0.0;
  for (const Sample& s : paper_trajectory()) {
    const Vector3d ref = model::link_torques(orig, s.theta, s.q, s.thetadot, s.thetaddot);
    diff = std::max(
        diff, (other.torques(s.theta, s.q, s.thetadot, s.thetaddot) - ref).cwiseAbs().maxCoeff());
    ref_peak = std::max(ref_peak, ref.cwiseAbs().maxCoeff());
  }
  EXPECT_GT(diff / ref_peak, 1e-3);
}

// A (theta, q) that does not close the loop is reported, not silently projected.
TEST(MujocoInverseDynamics, InconsistentPoseIsVisibleInTheResidual) {
  sim::ClosedLoopInverseDynamics id(test::off_centre_parameters());
  const Vector3d q(0.2, -0.1, 0.3);
  Vector3d theta = model::inverse_kinematics(q).theta;
  theta(1) += 1e-3;
  id.set_state(theta, q, Vector3d::Zero(), Vector3d::Zero());
  EXPECT_GT(id.state().closure_residual, 1e-4);
}

}  // namespace
}  // namespace hip
