// tests/mujoco/test_mechanism_model.cpp: the generated MuJoCo model is the mechanism of the
// parameters: its body frames are the model's frames (eq. 1, 5) at any pose, its total mass,
// first moment and inertia about O are the parameters', and its loop closures (MuJoCo's own
// equality-constraint Jacobian efc_J) admit exactly the free motions the inverse dynamics uses.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <random>
#include <stdexcept>

#include "firmware/model/jacobian.hpp"
#include "firmware/model/kinematics.hpp"
#include "sim/mujoco/closed_loop_inverse_dynamics.hpp"
#include "sim/mujoco/mujoco_model.hpp"
#include "tests/mujoco/test_parameters.hpp"

namespace hip {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using RowMat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

Matrix3d frame(const Vector3d& a, const Vector3d& b) {
  Matrix3d m;
  m << a, b, a.cross(b);
  return m;
}

Matrix3d body_xmat(const mjData* d, int body) {
  return Eigen::Map<const RowMat3>(d->xmat + 9 * body);
}

// Random poses well inside the workspace (away from the singularities).
std::vector<Vector3d> random_poses(int n) {
  std::mt19937_64 rng(20261214);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  std::vector<Vector3d> out;
  for (int k = 0; k < n; ++k) out.emplace_back(u(rng), u(rng), u(rng));
  return out;
}

// The parameters' inertia about O at (theta, q), from the model's frames.
struct MassMoments {
  double mass = 0.0;
  Vector3d first = Vector3d::Zero();  // sum m c (world)
  Matrix3d inertia_o = Matrix3d::Zero();
};

void add_body(MassMoments& mm, const model::RigidBody<double>& b, const Matrix3d& r) {
  const Vector3d c = r * b.com;
  mm.mass += b.mass;
  mm.first += b.mass * c;
  mm.inertia_o += r * b.inertia * r.transpose() +
                  b.mass * (c.squaredNorm() * Matrix3d::Identity() - c * c.transpose());
}

MassMoments parameter_moments(const model::Parameters<double>& p, const Vector3d& theta,
                              const Vector3d& q) {
  const Matrix3d pax = model::intermediate_axes(theta);
  const Matrix3d sax = model::platform_axes(q);
  MassMoments mm;
  for (int i = 0; i < 3; ++i) {
    add_body(mm, p.proximal[i], frame(Vector3d::Unit(i), pax.col(i)));  // eq. 2's N_i
    add_body(mm, p.distal[i], frame(pax.col(i), sax.col(i)));
  }
  add_body(mm, p.platform, model::rotation(q));
  add_body(mm, p.payload, model::rotation(q));
  return mm;
}

MassMoments mujoco_moments(const mjModel* m, const mjData* d) {
  MassMoments mm;
  for (int b = 1; b < m->nbody; ++b) {
    const double mass = m->body_mass[b];
    const Vector3d c = Eigen::Map<const Vector3d>(d->xipos + 3 * b);
    const Matrix3d r = Eigen::Map<const RowMat3>(d->ximat + 9 * b);
    const Vector3d principal = Eigen::Map<const Vector3d>(m->body_inertia + 3 * b);
    mm.mass += mass;
    mm.first += mass * c;
    mm.inertia_o += r * principal.asDiagonal() * r.transpose() +
                    mass * (c.squaredNorm() * Matrix3d::Identity() - c * c.transpose());
  }
  return mm;
}

TEST(MujocoModel, CompilesWithSevenTreeJointsAndTwoClosures) {
  sim::MujocoModel mj(test::off_centre_parameters());
  EXPECT_EQ(mj.model()->nv, 7);
  EXPECT_EQ(mj.model()->neq, 2);
  EXPECT_GE(mj.index().payload_body, 0);
  // Without a payload there is no payload body.
  model::Parameters<double> p = test::off_centre_parameters();
  p.payload = {};
  sim::MujocoModel bare(p);
  EXPECT_LT(bare.index().payload_body, 0);
}

TEST(MujocoModel, BadMassPropertiesGiveOneLineNamingTheBody) {
  model::Parameters<double> p = test::off_centre_parameters();
  p.distal[1].mass = -1.0;
  try {
    (void)sim::mechanism_mjcf(p);
    FAIL() << "negative mass accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("distal2"), std::string::npos) << e.what();
  }
  // MuJoCo's own compiler check (inertia violating the triangle inequality) surfaces as one line.
  p = test::off_centre_parameters();
  p.platform.inertia = Eigen::Vector3d(1e-3, 1e-3, 5e-3).asDiagonal();
  EXPECT_THROW(sim::MujocoModel bad(p), std::runtime_error);
}

TEST(MujocoModel, BodyFramesAreTheModelFramesAtEveryPose) {
  sim::ClosedLoopInverseDynamics id(test::off_centre_parameters());
  const sim::MechanismIndex& ix = id.mujoco().index();
  double worst = 0.0;
  for (const Vector3d& q : random_poses(200)) {
    const Vector3d theta = model::inverse_kinematics(q).theta;
    const sim::ClosedLoopState& s = id.set_state(theta, q, Vector3d::Zero(), Vector3d::Zero());
    EXPECT_LT(s.closure_residual, 1e-14);
    EXPECT_LT(s.orientation_residual, 1e-14);
    const mjData* d = id.mujoco().data();
    const Matrix3d pax = model::intermediate_axes(theta);
    const Matrix3d sax = model::platform_axes(q);
    for (int i = 0; i < 3; ++i) {
      const Matrix3d prox = frame(Vector3d::Unit(i), pax.col(i));  // eq. 2's N_i
      const Matrix3d dist = frame(pax.col(i), sax.col(i));
      worst = std::max(worst, (body_xmat(d, ix.proximal_body[i]) - prox).cwiseAbs().maxCoeff());
      worst = std::max(worst, (body_xmat(d, ix.distal_body[i]) - dist).cwiseAbs().maxCoeff());
      // The motor hinge angle is theta_i itself.
      EXPECT_DOUBLE_EQ(d->qpos[ix.theta_qpos[i]], theta(i));
    }
    worst = std::max(worst,
                     (body_xmat(d, ix.platform_body) - model::rotation(q)).cwiseAbs().maxCoeff());
    worst =
        std::max(worst, (body_xmat(d, ix.payload_body) - model::rotation(q)).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-14);
}

// Worst relative errors of the compiled mass properties: per body (MuJoCo's principal moments
// and axes give back the tensor) and of the whole mechanism's inertia about O at 50 poses.
struct InertiaErrors {
  double body = 0.0;
  double about_o = 0.0;
};

InertiaErrors inertia_errors(sim::InertiaForm form) {
  const model::Parameters<double> p = test::off_centre_parameters();
  sim::MjcfOptions options;
  options.inertia = form;
  sim::ClosedLoopInverseDynamics id(p, options);
  const mjModel* m = id.mujoco().model();
  const sim::MechanismIndex& ix = id.mujoco().index();
  double expected_mass = p.platform.mass + p.payload.mass;
  for (int i = 0; i < 3; ++i) expected_mass += p.proximal[i].mass + p.distal[i].mass;
  EXPECT_NEAR(mj_getTotalmass(m), expected_mass, 1e-14 * expected_mass);

  InertiaErrors e;
  for (int b = 1; b < m->nbody; ++b) {
    Eigen::Matrix<double, 3, 3, Eigen::RowMajor> r;
    mju_quat2Mat(r.data(), m->body_iquat + 4 * b);
    const Vector3d principal = Eigen::Map<const Vector3d>(m->body_inertia + 3 * b);
    const Matrix3d back = r * principal.asDiagonal() * r.transpose();
    const model::RigidBody<double>* rb = nullptr;
    for (int i = 0; i < 3; ++i) {
      if (b == ix.proximal_body[i]) rb = &p.proximal[i];
      if (b == ix.distal_body[i]) rb = &p.distal[i];
    }
    if (b == ix.platform_body) rb = &p.platform;
    if (b == ix.payload_body) rb = &p.payload;
    if (rb == nullptr) {
      ADD_FAILURE() << "unexpected body " << b;
      continue;
    }
    EXPECT_NEAR(m->body_mass[b], rb->mass, 1e-15 * rb->mass);
    EXPECT_LT((Eigen::Map<const Vector3d>(m->body_ipos + 3 * b) - rb->com).norm(), 1e-16);
    e.body = std::max(
        e.body, (back - rb->inertia).cwiseAbs().maxCoeff() / rb->inertia.cwiseAbs().maxCoeff());
  }
  for (const Vector3d& q : random_poses(50)) {
    const Vector3d theta = model::inverse_kinematics(q).theta;
    id.set_state(theta, q, Vector3d::Zero(), Vector3d::Zero());
    const MassMoments mj = mujoco_moments(m, id.mujoco().data());
    const MassMoments par = parameter_moments(p, theta, q);
    EXPECT_NEAR(mj.mass, par.mass, 1e-14 * par.mass);
    EXPECT_LT((mj.first - par.first).norm(), 1e-14 * par.first.norm());
    e.about_o = std::max(e.about_o, (mj.inertia_o - par.inertia_o).cwiseAbs().maxCoeff() /
                                        par.inertia_o.cwiseAbs().maxCoeff());
  }
  return e;
}

// MuJoCo's compiler diagonalizes each fullinertia (body_inertia, body_iquat) with an iterative
// eigen-solver that stops at ~1e-8 relative error of the reconstructed tensor (a diagonal tensor
// comes through exactly); diagonalized here (InertiaForm::kPrincipalAxes) the tensors arrive to
// round-off. That compiler tolerance, not our model, is the floor of the fullinertia comparison.
TEST(MujocoModel, TotalMassAndInertiaAboutOAreTheParameters) {
  const InertiaErrors full = inertia_errors(sim::InertiaForm::kFullInertia);
  const InertiaErrors principal = inertia_errors(sim::InertiaForm::kPrincipalAxes);
  std::printf(
      "[mujoco] compiled inertia, worst relative error per body / about O: "
      "fullinertia %.2e / %.2e, principal axes %.2e / %.2e\n",
      full.body, full.about_o, principal.body, principal.about_o);
  EXPECT_LT(full.body, 1e-7);
  EXPECT_LT(full.about_o, 1e-9);
  EXPECT_LT(principal.body, 1e-14);
  EXPECT_LT(principal.about_o, 1e-14);
}

// MuJoCo's equality-constraint rows (the <connect> closures, constraints enabled) vanish at the
// tree pose built from (theta, q), and Gamma spans their null space: efc_J Gamma = 0.
TEST(MujocoModel, FreeMotionsAreTheNullSpaceOfMujocosClosureJacobian) {
  const model::Parameters<double> p = test::off_centre_parameters();
  sim::ClosedLoopInverseDynamics id(p);
  sim::MujocoModel closed(p);  // constraints enabled
  mjModel* m = closed.model();
  mjData* d = closed.data();
  double worst_pos = 0.0, worst_null = 0.0;
  for (const Vector3d& q : random_poses(50)) {
    const Vector3d theta = model::inverse_kinematics(q).theta;
    const sim::ClosedLoopState& s =
        id.set_state(theta, q, Vector3d(0.3, -0.2, 0.5), Vector3d::Zero());
    for (int k = 0; k < 7; ++k) d->qpos[k] = s.qpos(k);
    mj_fwdPosition(m, d);
    ASSERT_EQ(d->nefc, 6);
    for (int r = 0; r < d->nefc; ++r) {
      ASSERT_EQ(d->efc_type[r], mjCNSTR_EQUALITY);
      worst_pos = std::max(worst_pos, std::abs(d->efc_pos[r]));
      const Eigen::Map<const Eigen::Matrix<double, 1, 7>> row(d->efc_J + 7 * r);
      worst_null = std::max(worst_null, (row * s.gamma).cwiseAbs().maxCoeff());
    }
    EXPECT_GT(s.rank_margin, 1e-3);
  }
  std::printf(
      "[mujoco] MuJoCo efc rows at the tree pose: |efc_pos| <= %.1e m, |efc_J Gamma| <= %.1e\n",
      worst_pos, worst_null);
  EXPECT_LT(worst_pos, 1e-15);
  EXPECT_LT(worst_null, 1e-14);
}

// The tree velocities and accelerations move the platform as q(t) prescribes: MuJoCo's platform
// angular velocity is E(q) qdot and its angular acceleration E qddot + Edot qdot (eq. 4's
// definition of q), which checks Gamma and the closure bias term independently of the model's J.
TEST(MujocoModel, TreeMotionReproducesThePlatformMotion) {
  sim::ClosedLoopInverseDynamics id(test::off_centre_parameters());
  mjModel* m = id.mujoco().model();
  mjData* d = id.mujoco().data();
  const int platform = id.mujoco().index().platform_body;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  double worst_w = 0.0, worst_a = 0.0;
  for (const Vector3d& q : random_poses(100)) {
    const Vector3d qd(u(rng), u(rng), u(rng)), qdd(u(rng), u(rng), u(rng));
    const Vector3d theta = model::inverse_kinematics(q).theta;
    const Vector3d thd = model::theta_rate(theta, q, qd);
    const Vector3d thdd = model::theta_accel(theta, q, qd, qdd);
    id.set_state(theta, q, thd, thdd);
    const int flags = m->opt.disableflags;
    m->opt.disableflags |= mjDSBL_GRAVITY;
    mj_rnePostConstraint(m, d);
    m->opt.disableflags = flags;
    mjtNum vel[6], acc[6];
    mj_objectVelocity(m, d, mjOBJ_XBODY, platform, vel, 0);
    mj_objectAcceleration(m, d, mjOBJ_XBODY, platform, acc, 0);
    const Vector3d w = model::angular_velocity_matrix(q) * qd;
    const Vector3d wd =
        model::angular_velocity_matrix(q) * qdd + model::angular_velocity_matrix_dot(q, qd) * qd;
    worst_w = std::max(worst_w, (Eigen::Map<const Vector3d>(vel) - w).norm() / (1.0 + w.norm()));
    worst_a = std::max(worst_a, (Eigen::Map<const Vector3d>(acc) - wd).norm() / (1.0 + wd.norm()));
  }
  std::printf(
      "[mujoco] platform motion from the tree state vs E(q) qdot, E qddot + Edot qdot: "
      "%.1e, %.1e (relative)\n",
      worst_w, worst_a);
  EXPECT_LT(worst_w, 1e-13);
  EXPECT_LT(worst_a, 1e-12);
}

// The same generator as a forward-simulation plant: with the closures enabled and stiffened
// (solref timeconst 2 ms), a free swing under gravity from eq. 36's start pose keeps the loops
// closed to well under a millimetre per 10 cm. Only a sanity check of the plant variant; its
// fidelity (constraint softness vs accuracy) belongs to whoever builds the plant on it.
TEST(MujocoModel, ForwardSimulationKeepsTheLoopsClosed) {
  const model::Parameters<double> p = test::off_centre_parameters();
  sim::MjcfOptions plant_options;
  plant_options.timestep = 5e-4;
  plant_options.solref = {0.002, 1.0};
  sim::MujocoModel plant(p, plant_options);
  sim::ClosedLoopInverseDynamics id(p);
  const Vector3d q0(0.0, 0.5, 0.0);
  id.set_state(model::inverse_kinematics(q0).theta, q0, Vector3d::Zero(), Vector3d::Zero());
  mjData* d = plant.data();
  for (int k = 0; k < 7; ++k) d->qpos[k] = id.state().qpos(k);
  double worst = 0.0, travel = 0.0;
  for (int step = 0; step < 2000; ++step) {  // 1 s
    mj_step(plant.model(), d);
    for (int r = 0; r < d->nefc; ++r) worst = std::max(worst, std::abs(d->efc_pos[r]));
    travel = std::max(travel, std::abs(d->qpos[plant.index().theta_qpos[0]] -
                                       id.state().qpos(plant.index().theta_qpos[0])));
  }
  std::printf(
      "[mujoco] forward simulation 1 s: worst closure gap %.2e m, motor 1 travel %.2f rad\n", worst,
      travel);
  EXPECT_GT(travel, 0.05);  // it did swing
  EXPECT_LT(worst, 1e-4);
}

}  // namespace
}  // namespace hip
