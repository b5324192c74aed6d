// sim/identify/base_parameters.cpp: see base_parameters.hpp.
#include "sim/identify/base_parameters.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <cmath>
#include <random>

#include "firmware/model/inverse_dynamics.hpp"
#include "firmware/model/workspace.hpp"

namespace hip::identify {

BaseParameters find_base_parameters(const model::Parameters<double>& nominal, int samples,
                                    std::uint64_t seed) {
  BaseParameters b;
  b.known = known_constants(nominal);
  b.scale = parameter_scale(nominal);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> pose(-0.6, 0.6), rate(-1.5, 1.5), accel(-6.0, 6.0);
  Eigen::MatrixXd y(3 * samples, kParameterCount);
  int n = 0;
  while (n < samples) {
    const Vec3d q(pose(rng), pose(rng), pose(rng));
    if (model::singularity_margin(q) < 0.2) continue;
    const Vec3d qd(rate(rng), rate(rng), rate(rng)), qdd(accel(rng), accel(rng), accel(rng));
    const auto id = model::inverse_dynamics(nominal, q, qd, qdd);
    if (id.status != model::KinStatus::kOk) continue;
    MotorState x{id.theta, id.thetadot, id.thetaddot, q};
    y.middleRows<3>(3 * n) = regressor(x, b.known, {true, true, true}) * b.scale.asDiagonal();
    ++n;
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(y);
  qr.setThreshold(1e-9);
  b.rank = static_cast<int>(qr.rank());
  const int r = b.rank;
  const Eigen::MatrixXd rm =
      qr.matrixR().topRows(kParameterCount).template triangularView<Eigen::Upper>();
  const auto& perm = qr.colsPermutation().indices();
  b.base.resize(static_cast<std::size_t>(r));
  for (int k = 0; k < r; ++k) b.base[static_cast<std::size_t>(k)] = perm(k);
  // K = R11^-1 R12 (scaled), beta_s = phi_s1 + K phi_s2; in units: beta = D_1 beta_s.
  const Eigen::MatrixXd r11 = rm.topLeftCorner(r, r);
  const Eigen::MatrixXd r12 = rm.topRightCorner(r, kParameterCount - r);
  const Eigen::MatrixXd k = r11.template triangularView<Eigen::Upper>().solve(r12);
  b.T = Eigen::MatrixXd::Zero(r, kParameterCount);
  for (int i = 0; i < r; ++i) {
    const int bi = perm(i);
    b.T(i, bi) = 1.0;
    for (int j = 0; j < kParameterCount - r; ++j) {
      const int nj = perm(r + j);
      const double v = k(i, j) * b.scale(bi) / b.scale(nj);
      if (std::abs(k(i, j)) > 1e-9) b.T(i, nj) = v;
    }
  }
  return b;
}

std::string BaseParameters::description(int k) const {
  const Eigen::RowVectorXd row = T.row(k);
  std::string s = parameter_name(base[static_cast<std::size_t>(k)]);
  for (int j = 0; j < kParameterCount; ++j) {
    if (j == base[static_cast<std::size_t>(k)] || row(j) == 0.0) continue;
    s += fmt::format(" {} {:.4g} {}", row(j) < 0 ? "-" : "+", std::abs(row(j)), parameter_name(j));
  }
  return s;
}

Eigen::MatrixXd base_columns(const BaseParameters& b, const Eigen::MatrixXd& y_full) {
  Eigen::MatrixXd y(y_full.rows(), b.rank);
  for (int k = 0; k < b.rank; ++k) y.col(k) = y_full.col(b.base[static_cast<std::size_t>(k)]);
  return y;
}

double column_normalised_condition(const Eigen::MatrixXd& y) {
  Eigen::MatrixXd n = y;
  for (Eigen::Index j = 0; j < n.cols(); ++j) {
    const double c = n.col(j).norm();
    if (c > 0) n.col(j) /= c;
  }
  // Singular values from the small Gram matrix (n^T n is r x r): ample precision for the
  // conditions of interest (well below 1e6) and far cheaper than an SVD of the tall n.
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(n.transpose() * n,
                                                           Eigen::EigenvaluesOnly);
  const auto& ev = eig.eigenvalues();
  return ev(0) > 0 ? std::sqrt(ev(ev.size() - 1) / ev(0)) : INFINITY;
}

}  // namespace hip::identify
