// sim/mujoco/closed_loop_inverse_dynamics.hpp: actuator torques of the closed-loop hip joint
// computed by MuJoCo, as an independent check of firmware/model's dynamics.
//
// MuJoCo's loop closures are soft, so forward simulation cannot give exact torques. Instead
// (virtual work on the open tree of mechanism_mjcf.hpp, x = the 7 tree joint angles):
//   1. the tree pose: theta_i on the motor hinges; phi_i and psi from the closed-loop pose q
//      (distal_i must carry S_i(q), the platform must be at R(q)); the residual of the
//      closures is reported, so an inconsistent (theta, q) is visible;
//   2. the closure constraint c(x) = 0 (the points r S_i of distal_i and of the platform coincide,
//      i = 2, 3): its Jacobian C = [C_a C_u] from MuJoCo's mj_jacSite; the free motions are
//      xdot = Gamma thetadot with Gamma = [I; -C_u^+ C_a] (C_u: 6x4, rank 4 off singularities,
//      the two radial rows are redundant but consistent);
//   3. the accelerations: C xddot + Cdot xdot = 0, where Cdot xdot is the relative acceleration
//      of the two points at xddot = 0. MuJoCo gives it exactly: mj_rnePostConstraint with
//      qacc = 0 (gravity off) fills the bodies' velocity-product accelerations and
//      mj_objectAcceleration adds the omega x v term for the point. So xddot = Gamma thetaddot
//      - C_u^+ Cdot xdot, all analytic: no finite differences, round-off only (~1e-15 relative:
//      the torques then agree with firmware/model to ~2e-15 of their peak with
//      InertiaForm::kPrincipalAxes, ~1e-11 with fullinertia, MuJoCo's compiler's eigen-solver
//      being the limit there, see mechanism_mjcf.hpp);
//   4. the open tree's generalized forces Q = M(x) xddot + c(x, xdot) + g(x) (mj_rne, or
//      mj_inverse with the constraint solver disabled: identical with zero armature);
//   5. tau = Gamma^T Q: for every free motion delta x = Gamma delta theta the loop's constraint
//      forces do no work, so Q . delta x = tau . delta theta.
// None of this uses the model's Jacobian, its accelerations or its dynamics; only R(q) (eq. 4,
// the definition of q) is shared.
#pragma once

#include <Eigen/Core>

#include "firmware/model/parameters.hpp"
#include "sim/mujoco/mujoco_model.hpp"

namespace hip::sim {

using TreeVector = Eigen::Matrix<double, 7, 1>;  // MuJoCo dof order
using TreeMap = Eigen::Matrix<double, 7, 3>;     // Gamma: tree velocities per thetadot

// Which MuJoCo routine gives the open tree's generalized forces.
enum class TreeForces { kRne, kInverse };

struct ClosedLoopState {
  TreeVector qpos = TreeVector::Zero();
  TreeVector qvel = TreeVector::Zero();
  TreeVector qacc = TreeVector::Zero();
  TreeMap gamma = TreeMap::Zero();
  // max over chains of |point on distal_i - point on platform| / anchor radius, and the platform
  // orientation error |R_mujoco - R(q)|_max: both ~1e-16 for a consistent (theta, q).
  double closure_residual = 0.0;
  double orientation_residual = 0.0;
  // Smallest |diagonal| of the QR factor of C_u relative to the largest: ~0 at a type-2
  // (platform) singularity, where the free motions are not determined by thetadot.
  double rank_margin = 0.0;
};

class ClosedLoopInverseDynamics {
 public:
  // Builds its own MuJoCo model of `params` (constraint solver disabled: the closures enter
  // through Gamma only). `options` sets the anchor radius and, for the rotor check, armature.
  explicit ClosedLoopInverseDynamics(const model::Parameters<double>& params,
                                     const MjcfOptions& options = {});

  // Steps 1-3: the open tree's state consistent with the closed loop. Leaves MuJoCo's data
  // at that state (kinematics, com, velocities computed).
  const ClosedLoopState& set_state(const Eigen::Vector3d& theta, const Eigen::Vector3d& q,
                                   const Eigen::Vector3d& thetadot,
                                   const Eigen::Vector3d& thetaddot);

  // Steps 4-5 at the last set_state: actuator torques (N m, dual to theta), including any joint
  // armature (MjcfOptions::rotor_armature) in both variants.
  Eigen::Vector3d torques(TreeForces forces = TreeForces::kRne);

  // Both in one call.
  Eigen::Vector3d torques(const Eigen::Vector3d& theta, const Eigen::Vector3d& q,
                          const Eigen::Vector3d& thetadot, const Eigen::Vector3d& thetaddot,
                          TreeForces forces = TreeForces::kRne);

  const ClosedLoopState& state() const { return state_; }
  MujocoModel& mujoco() { return mj_; }
  const MujocoModel& mujoco() const { return mj_; }

 private:
  void pose(const Eigen::Vector3d& theta, const Eigen::Vector3d& q);

  MujocoModel mj_;
  double anchor_radius_;
  Eigen::Matrix3d platform_in_distal1_;  // platform frame at psi = 0 seen from distal_1
  ClosedLoopState state_{};
};

}  // namespace hip::sim
