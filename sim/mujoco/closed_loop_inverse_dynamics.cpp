// sim/mujoco/closed_loop_inverse_dynamics.cpp: MuJoCo inverse dynamics of the closed loop
// (method in closed_loop_inverse_dynamics.hpp).
#include "sim/mujoco/closed_loop_inverse_dynamics.hpp"

#include <Eigen/QR>
#include <algorithm>
#include <array>
#include <cmath>

#include "firmware/model/rotation.hpp"

namespace hip::sim {
namespace {

using RowMat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
using SiteJac = Eigen::Matrix<double, 3, 7, Eigen::RowMajor>;
using ClosureJac = Eigen::Matrix<double, 6, 7>;

Eigen::Map<const RowMat3> xmat(const mjData* d, int body) {
  return Eigen::Map<const RowMat3>(d->xmat + 9 * body);
}
Eigen::Map<const Eigen::Vector3d> site_pos(const mjData* d, int site) {
  return Eigen::Map<const Eigen::Vector3d>(d->site_xpos + 3 * site);
}

// The platform axes s_i in the platform frame (eq. 5): e_y, e_z, -e_x.
const std::array<Eigen::Vector3d, 3> kS{Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ(),
                                        -Eigen::Vector3d::UnitX()};

Eigen::Matrix3d rot_x(double a) {
  Eigen::Matrix3d r;
  r << 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a);
  return r;
}

}  // namespace

ClosedLoopInverseDynamics::ClosedLoopInverseDynamics(const model::Parameters<double>& params,
                                                     const MjcfOptions& options)
    : mj_(params, options), anchor_radius_(options.anchor_radius) {
  mjModel* m = mj_.model();
  m->opt.disableflags |= mjDSBL_CONSTRAINT;
  RowMat3 rel;
  mju_quat2Mat(rel.data(), m->body_quat + 4 * mj_.index().platform_body);
  platform_in_distal1_ = rel;
}

void ClosedLoopInverseDynamics::pose(const Eigen::Vector3d& theta, const Eigen::Vector3d& q) {
  const mjModel* m = mj_.model();
  mjData* d = mj_.data();
  const MechanismIndex& ix = mj_.index();
  mju_zero(d->qpos, m->nq);
  for (int i = 0; i < 3; ++i) d->qpos[ix.theta_qpos[i]] = theta(i);
  mj_kinematics(m, d);  // distal frames at phi = 0 carry P_i(theta) as their x axis
  const Eigen::Matrix3d r = model::rotation<double>(q);
  Eigen::Matrix3d distal1;
  for (int i = 0; i < 3; ++i) {
    // phi_i turns distal_i about its x axis until its y axis is S_i = R s_i.
    const Eigen::Matrix3d at_zero = xmat(d, ix.distal_body[i]);
    const Eigen::Vector3d s = at_zero.transpose() * (r * kS[i]);
    const double phi = std::atan2(s(2), s(1));
    d->qpos[ix.phi_qpos[i]] = phi;
    if (i == 0) distal1 = at_zero * rot_x(phi);
  }
  // psi turns the platform about its y axis (S_1) until its frame is R(q).
  const Eigen::Matrix3d y_turn = (distal1 * platform_in_distal1_).transpose() * r;
  d->qpos[ix.psi_qpos] = std::atan2(y_turn(0, 2), y_turn(0, 0));
  mj_kinematics(m, d);
  mj_comPos(m, d);

  state_.orientation_residual = (xmat(d, ix.platform_body) - r).cwiseAbs().maxCoeff();
  double gap = 0.0;
  for (int i = 0; i < 3; ++i) {
    gap = std::max(gap, (site_pos(d, ix.distal_site[i]) - site_pos(d, ix.platform_site[i])).norm());
  }
  state_.closure_residual = gap / anchor_radius_;
  for (int k = 0; k < 7; ++k) state_.qpos(k) = d->qpos[k];
}

const ClosedLoopState& ClosedLoopInverseDynamics::set_state(const Eigen::Vector3d& theta,
                                                            const Eigen::Vector3d& q,
                                                            const Eigen::Vector3d& thetadot,
                                                            const Eigen::Vector3d& thetaddot) {
  mjModel* m = mj_.model();
  mjData* d = mj_.data();
  const MechanismIndex& ix = mj_.index();
  pose(theta, q);

  // Closure Jacobian of chains 2 and 3 (rows: point on distal_i minus point on the platform).
  ClosureJac c;
  SiteJac a, b;
  for (int k = 0; k < 2; ++k) {
    mj_jacSite(m, d, a.data(), nullptr, ix.distal_site[k + 1]);
    mj_jacSite(m, d, b.data(), nullptr, ix.platform_site[k + 1]);
    c.middleRows<3>(3 * k) = a - b;
  }
  const std::array<int, 4> u{ix.phi_dof[0], ix.psi_dof, ix.phi_dof[1], ix.phi_dof[2]};
  Eigen::Matrix<double, 6, 3> c_a;
  Eigen::Matrix<double, 6, 4> c_u;
  for (int i = 0; i < 3; ++i) c_a.col(i) = c.col(ix.theta_dof[i]);
  for (int j = 0; j < 4; ++j) c_u.col(j) = c.col(u[j]);
  const Eigen::ColPivHouseholderQR<Eigen::Matrix<double, 6, 4>> qr(c_u);
  const auto diag = qr.matrixR().diagonal().cwiseAbs();
  state_.rank_margin = diag(3) / std::max(diag(0), 1e-300);
  const Eigen::Matrix<double, 4, 3> x = qr.solve(-c_a);

  state_.gamma.setZero();
  for (int i = 0; i < 3; ++i) state_.gamma(ix.theta_dof[i], i) = 1.0;
  for (int j = 0; j < 4; ++j) state_.gamma.row(u[j]) = x.row(j);

  state_.qvel = state_.gamma * thetadot;
  for (int k = 0; k < 7; ++k) d->qvel[k] = state_.qvel(k);
  mj_comVel(m, d);

  // Cdot xdot: relative acceleration of the closure points at xddot = 0, without gravity.
  mju_zero(d->qacc, m->nv);
  const int flags = m->opt.disableflags;
  m->opt.disableflags |= mjDSBL_GRAVITY;
  mj_rnePostConstraint(m, d);
  m->opt.disableflags = flags;
  Eigen::Matrix<double, 6, 1> bias;
  for (int k = 0; k < 2; ++k) {
    mjtNum acc_d[6], acc_p[6];
    mj_objectAcceleration(m, d, mjOBJ_SITE, ix.distal_site[k + 1], acc_d, 0);
    mj_objectAcceleration(m, d, mjOBJ_SITE, ix.platform_site[k + 1], acc_p, 0);
    for (int j = 0; j < 3; ++j) bias(3 * k + j) = acc_d[3 + j] - acc_p[3 + j];
  }
  const Eigen::Vector4d u_bias = qr.solve(-bias);
  state_.qacc = state_.gamma * thetaddot;
  for (int j = 0; j < 4; ++j) state_.qacc(u[j]) += u_bias(j);
  for (int k = 0; k < 7; ++k) d->qacc[k] = state_.qacc(k);
  return state_;
}

Eigen::Vector3d ClosedLoopInverseDynamics::torques(TreeForces forces) {
  const mjModel* m = mj_.model();
  mjData* d = mj_.data();
  TreeVector f;
  if (forces == TreeForces::kRne) {
    mj_rne(m, d, 1, f.data());
    // mj_rne leaves out the joints' armature; mj_inverse adds it.
    for (int k = 0; k < 7; ++k) f(k) += m->dof_armature[k] * d->qacc[k];
  } else {
    mj_inverse(m, d);
    for (int k = 0; k < 7; ++k) f(k) = d->qfrc_inverse[k];
  }
  return state_.gamma.transpose() * f;
}

Eigen::Vector3d ClosedLoopInverseDynamics::torques(const Eigen::Vector3d& theta,
                                                   const Eigen::Vector3d& q,
                                                   const Eigen::Vector3d& thetadot,
                                                   const Eigen::Vector3d& thetaddot,
                                                   TreeForces forces) {
  set_state(theta, q, thetadot, thetaddot);
  return torques(forces);
}

}  // namespace hip::sim
