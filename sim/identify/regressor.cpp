// sim/identify/regressor.cpp: see regressor.hpp.
#include "sim/identify/regressor.hpp"

#include <algorithm>
#include <cmath>

#include "firmware/model/dynamics_model.hpp"
#include "firmware/model/kinematics.hpp"

namespace hip::identify {
namespace {

using Mat3d = Eigen::Matrix3d;

// The six independent entries of a symmetric 3x3 matrix in phi's order.
constexpr int kSymRow[6] = {0, 0, 0, 1, 1, 2};
constexpr int kSymCol[6] = {0, 1, 2, 1, 2, 2};

void put_body(ParamVector& phi, int offset, const Mat3d& inertia_o, const Vec3d& mc) {
  for (int k = 0; k < 6; ++k) phi(offset + k) = inertia_o(kSymRow[k], kSymCol[k]);
  phi.segment<3>(offset + 6) = mc;
}

// The DynamicsModel whose only nonzero constant is mass parameter j (< kDriveOffset).
model::DynamicsModel<double> unit_model(int j, const Vec3d& gravity) {
  // Eigen's fixed-size members are not zeroed by {}: every one is set here.
  model::DynamicsModel<double> d;
  for (std::size_t i = 0; i < 3; ++i) {
    d.proximal_ixx[i] = 0.0;
    d.proximal_mc[i].setZero();
    d.distal_inertia[i].setZero();
    d.distal_mc[i].setZero();
  }
  d.platform_inertia.setZero();
  d.platform_mc.setZero();
  d.gravity = gravity;
  auto unit_body = [&](Mat3d& inertia, Vec3d& mc, int k) {
    if (k < 6) {
      inertia(kSymRow[k], kSymCol[k]) = 1.0;
      inertia(kSymCol[k], kSymRow[k]) = 1.0;
    } else {
      mc(k - 6) = 1.0;
    }
  };
  if (j < kDistalOffset) {
    const auto i = static_cast<std::size_t>(j / kProximalParams);
    const int k = j % kProximalParams;
    if (k == 0)
      d.proximal_ixx[i] = 1.0;
    else
      d.proximal_mc[i](k - 1) = 1.0;
  } else if (j < kPlatformOffset) {
    const auto i = static_cast<std::size_t>((j - kDistalOffset) / kBodyParams);
    unit_body(d.distal_inertia[i], d.distal_mc[i], (j - kDistalOffset) % kBodyParams);
  } else {
    unit_body(d.platform_inertia, d.platform_mc, j - kPlatformOffset);
  }
  return d;
}

}  // namespace

KnownConstants known_constants(const model::Parameters<double>& p) {
  KnownConstants k;
  k.gravity = p.gravity;
  for (std::size_t i = 0; i < 3; ++i) {
    k.gear_ratio[i] = p.drive[i].gear_ratio;
    k.gear_efficiency[i] = p.drive[i].gear_efficiency;
  }
  return k;
}

ParamVector parameter_vector(const model::Parameters<double>& p) {
  const model::DynamicsModel<double> d = model::make_dynamics_model(p);
  ParamVector phi = ParamVector::Zero();
  for (std::size_t i = 0; i < 3; ++i) {
    const int n = static_cast<int>(i);
    phi(kProximalOffset + kProximalParams * n) = d.proximal_ixx[i];
    phi.segment<3>(kProximalOffset + kProximalParams * n + 1) = d.proximal_mc[i];
    put_body(phi, kDistalOffset + kBodyParams * n, d.distal_inertia[i], d.distal_mc[i]);
    const model::Drive<double>& dr = p.drive[i];
    phi(kDriveOffset + kDriveParams * n) = dr.rotor_inertia;
    phi(kDriveOffset + kDriveParams * n + 1) = dr.viscous;
    phi(kDriveOffset + kDriveParams * n + 2) = dr.coulomb;
  }
  put_body(phi, kPlatformOffset, d.platform_inertia, d.platform_mc);
  return phi;
}

Eigen::Matrix<double, 3, kDriveOffset> link_regressor(const MotorState& x, const Vec3d& gravity) {
  // The kinematics of link_torques_from (dynamics_model.hpp), once for all columns.
  const model::ConstraintGradients<double> g = model::constraint_gradients(x.theta, x.q);
  const Mat3d m_inv = g.m.inverse();
  const Vec3d omega_p = -(m_inv * g.a_diag.cwiseProduct(x.thetadot));
  const Vec3d h = model::constraint_accel_bias(g, x.thetadot, omega_p);
  const Vec3d omegadot_p = -(m_inv * (g.a_diag.cwiseProduct(x.thetaddot) + h));
  const model::ChainStates<double> chains =
      model::chain_states_from(g, x.thetadot, x.thetaddot, omega_p);
  Eigen::Matrix<double, 3, kDriveOffset> y;
  for (int j = 0; j < kDriveOffset; ++j)
    y.col(j) = model::link_torques_on_loop(unit_model(j, gravity), chains, g.r, m_inv, omega_p,
                                           omegadot_p);
  return y;
}

RegressorRows regressor(const MotorState& x, const KnownConstants& k,
                        const std::array<bool, 3>& motoring) {
  RegressorRows y = RegressorRows::Zero();
  y.leftCols<kDriveOffset>() = link_regressor(x, k.gravity);
  for (std::size_t i = 0; i < 3; ++i) {
    const int r = static_cast<int>(i);
    const double n = k.gear_ratio[i], eta = k.gear_efficiency[i];
    y.row(r).leftCols<kDriveOffset>() *= motoring[i] ? 1.0 / (n * eta) : eta / n;
    const double speed = n * x.thetadot(r);
    const int c = kDriveOffset + kDriveParams * r;
    y(r, c) = n * x.thetaddot(r);
    y(r, c + 1) = speed;
    y(r, c + 2) = speed > 0 ? 1.0 : (speed < 0 ? -1.0 : 0.0);
  }
  return y;
}

bool pose_of(const Vec3d& theta, const Vec3d& q_guess, Vec3d& q) {
  const model::FkResult<double> fk = model::forward_kinematics(theta, q_guess, 30);
  if (fk.status != model::KinStatus::kOk) return false;
  q = fk.q;
  return true;
}

std::string parameter_name(int j) {
  static const char* const kBody[kBodyParams] = {"Ixx", "Ixy", "Ixz", "Iyy", "Iyz",
                                                 "Izz", "mcx", "mcy", "mcz"};
  static const char* const kProx[kProximalParams] = {"Ixx", "mcx", "mcy", "mcz"};
  static const char* const kDrive[kDriveParams] = {"rotor_inertia", "viscous", "coulomb"};
  if (j < kDistalOffset)
    return "proximal_" + std::to_string(j / kProximalParams + 1) + "." + kProx[j % kProximalParams];
  if (j < kPlatformOffset)
    return "distal_" + std::to_string((j - kDistalOffset) / kBodyParams + 1) + "." +
           kBody[(j - kDistalOffset) % kBodyParams];
  if (j < kDriveOffset) return std::string("platform.") + kBody[j - kPlatformOffset];
  return "drive_" + std::to_string((j - kDriveOffset) / kDriveParams + 1) + "." +
         kDrive[(j - kDriveOffset) % kDriveParams];
}

ParamVector parameter_scale(const model::Parameters<double>& p) {
  const ParamVector phi = parameter_vector(p);
  ParamVector s = ParamVector::Zero();
  auto group = [&](int from, int count, double floor) {
    const double m = std::max(phi.segment(from, count).cwiseAbs().maxCoeff(), floor);
    s.segment(from, count).setConstant(m);
  };
  for (int i = 0; i < 3; ++i) {
    group(kProximalOffset + kProximalParams * i, 1, 1e-6);
    group(kProximalOffset + kProximalParams * i + 1, 3, 1e-4);
    group(kDistalOffset + kBodyParams * i, 6, 1e-6);
    group(kDistalOffset + kBodyParams * i + 6, 3, 1e-4);
    const int d = kDriveOffset + kDriveParams * i;
    group(d, 1, 1e-7);
    group(d + 2, 1, 1e-3);
    // Viscous: the torque of the Coulomb scale at 1 rad/s.
    s(d + 1) = std::max(std::abs(phi(d + 1)), s(d + 2) / 1.0);
  }
  group(kPlatformOffset, 6, 1e-6);
  group(kPlatformOffset + 6, 3, 1e-4);
  return s;
}

}  // namespace hip::identify
