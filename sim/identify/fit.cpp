// sim/identify/fit.cpp: see fit.hpp.
#include "sim/identify/fit.hpp"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "firmware/model/body_frames.hpp"
#include "firmware/model/dynamics_model.hpp"
#include "sim/identify/band_limit.hpp"

namespace hip::identify {
namespace {

// The prior's standard deviation of every base parameter, as a fraction of its scale.
constexpr double kPriorSd = 0.3;
// The torque noise assumed for the unweighted first pass (N m), which sets the prior's weight
// there.
constexpr double kFirstPassSigma = 5e-3;

constexpr int kSymRowFit[6] = {0, 0, 0, 1, 1, 2};
constexpr int kSymColFit[6] = {0, 1, 2, 1, 2, 2};

// Y at a sample with the gear's direction taken from phi's own prediction of the link torque.
RegressorRows rows_for(const MotorState& x, const KnownConstants& k, const ParamVector& phi) {
  RegressorRows y = regressor(x, k, {true, true, true});
  for (std::size_t i = 0; i < 3; ++i) {
    const int r = static_cast<int>(i);
    const double eta = k.gear_efficiency[i];
    if (eta == 1.0) continue;
    const double link = y.row(r).leftCols<kDriveOffset>().dot(phi.head<kDriveOffset>());
    if (link * x.thetadot(r) < 0) y.row(r).leftCols<kDriveOffset>() *= eta * eta;
  }
  return y;
}

bool is_friction(int phi_index) {
  return phi_index >= kDriveOffset && (phi_index - kDriveOffset) % kDriveParams != 0;
}

// Least squares on the columns in `free` of the row-weighted y, with the prior rows
// (beta_k - beta0_k) / (prior_sd scale_k) = 0 appended (scaled by prior_weight); the other
// columns are zero.
Eigen::VectorXd solve_on(const Eigen::MatrixXd& y, const Eigen::VectorXd& t,
                         const std::vector<int>& free, const Eigen::VectorXd& col_scale,
                         const Eigen::VectorXd& beta0, double prior_weight) {
  const auto m = static_cast<Eigen::Index>(free.size());
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(y.rows() + m, m);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(y.rows() + m);
  rhs.head(y.rows()) = t;
  for (Eigen::Index j = 0; j < m; ++j) {
    const int k = free[static_cast<std::size_t>(j)];
    a.col(j).head(y.rows()) = y.col(k) * col_scale(k);
    a(y.rows() + j, j) = prior_weight / kPriorSd;
    rhs(y.rows() + j) = prior_weight / kPriorSd * beta0(k) / col_scale(k);
  }
  const Eigen::VectorXd s = a.colPivHouseholderQr().solve(rhs);
  Eigen::VectorXd beta = Eigen::VectorXd::Zero(y.cols());
  for (Eigen::Index j = 0; j < m; ++j)
    beta(free[static_cast<std::size_t>(j)]) = s(j) * col_scale(free[static_cast<std::size_t>(j)]);
  return beta;
}

std::string check_inertia(const Eigen::Matrix3d& i, const std::string& name) {
  const Eigen::Vector3d ev =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(i, Eigen::EigenvaluesOnly).eigenvalues();
  if (!(ev(0) > 0))
    return fmt::format(
        "{}: inertia about the centre of mass not positive definite (smallest principal moment "
        "{:.3g} kg m^2)",
        name, ev(0));
  if (ev(0) + ev(1) < ev(2) * (1 - 1e-9))
    return fmt::format("{}: principal moments {:.3g}, {:.3g}, {:.3g} kg m^2 violate I1 + I2 >= I3",
                       name, ev(0), ev(1), ev(2));
  return {};
}

// Sigma = tr(I)/2 1 - I, the second moment of mass of a body with inertia I (both about the same
// point). A real body has Sigma positive semi-definite about every point; about its centre of
// mass Sigma_c = Sigma_O - h h^T / m (h = m c the first moment), which holds for some mass m
// exactly when Sigma_O is positive definite (then for every m >= h^T Sigma_O^-1 h). Mass never
// enters these dynamics, so consistency is a condition on Sigma_O, and the mass written out is
// the nominal one or, if the fitted moments need more, the least that makes Sigma_c definite.
Eigen::Matrix3d second_moment(const Eigen::Matrix3d& i) {
  return 0.5 * i.trace() * Eigen::Matrix3d::Identity() - i;
}
Eigen::Matrix3d inertia_of(const Eigen::Matrix3d& sigma) {
  return sigma.trace() * Eigen::Matrix3d::Identity() - sigma;
}

Eigen::Matrix3d body_inertia_o(const ParamVector& phi, int offset) {
  Eigen::Matrix3d io;
  io << phi(offset), phi(offset + 1), phi(offset + 2), phi(offset + 1), phi(offset + 3),
      phi(offset + 4), phi(offset + 2), phi(offset + 4), phi(offset + 5);
  return io;
}

// The mass parameters_from writes: nominal, or 1.25 h^T Sigma_O^-1 h if that is more.
double consistent_mass(const Eigen::Matrix3d& io, const Vec3d& h, double nominal_mass) {
  const Eigen::Matrix3d sigma = second_moment(io);
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(sigma);
  if (ldlt.info() != Eigen::Success) return nominal_mass;
  return std::max(nominal_mass, 1.25 * h.dot(ldlt.solve(h)));
}

// The nearest physically consistent phi body by body: each body's second moment about O clipped
// at a small floor (a fraction of the nominal body's smallest), each rotor's share of the axial
// inertia kept positive, friction not negative.
ParamVector make_consistent(ParamVector phi, const model::Parameters<double>& nominal) {
  auto body = [&](int offset, const Eigen::Matrix3d& nominal_io) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> nom(second_moment(nominal_io),
                                                             Eigen::EigenvaluesOnly);
    const double floor = std::max(0.05 * nom.eigenvalues()(0), 1e-12);
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(
        second_moment(body_inertia_o(phi, offset)));
    const Eigen::Matrix3d clipped = eig.eigenvectors() *
                                    eig.eigenvalues().cwiseMax(floor).asDiagonal() *
                                    eig.eigenvectors().transpose();
    const Eigen::Matrix3d io = inertia_of(clipped);
    for (int k = 0; k < 6; ++k) phi(offset + k) = io(kSymRowFit[k], kSymColFit[k]);
  };
  const model::DynamicsModel<double> d0 = model::make_dynamics_model(nominal);
  for (std::size_t i = 0; i < 3; ++i) {
    const int n = static_cast<int>(i);
    body(kDistalOffset + kBodyParams * n, d0.distal_inertia[i]);
    const model::RigidBody<double>& pr = nominal.proximal[i];
    const int o = kProximalOffset + kProximalParams * n, od = kDriveOffset + kDriveParams * n;
    const model::Drive<double>& d = nominal.drive[i];
    const Vec3d c = phi.segment<3>(o + 1) / pr.mass;
    const double link_axial = pr.inertia(0, 0) + pr.mass * (c(1) * c(1) + c(2) * c(2));
    const double k = 1.0 / (d.gear_ratio * d.gear_ratio * d.gear_efficiency);
    const double rotor = phi(od) + (phi(o) - link_axial) * k;
    if (rotor < 0.05 * d.rotor_inertia) phi(od) += 0.05 * d.rotor_inertia - rotor;
    phi(od + 1) = std::max(phi(od + 1), 0.0);
    phi(od + 2) = std::max(phi(od + 2), 0.0);
  }
  body(kPlatformOffset, d0.platform_inertia);
  return phi;
}

}  // namespace

std::vector<Vec3d> predict(const ParamVector& phi, const KnownConstants& k,
                           const std::vector<Sample>& samples) {
  std::vector<Vec3d> out;
  out.reserve(samples.size());
  for (const Sample& s : samples) out.push_back(rows_for(s.x, k, phi) * phi);
  return out;
}

TorqueError torque_error(const std::vector<Vec3d>& predicted, const std::vector<Sample>& samples) {
  TorqueError e;
  if (samples.empty()) return e;
  Vec3d sum2 = Vec3d::Zero();
  for (std::size_t n = 0; n < samples.size(); ++n) {
    sum2 += (predicted[n] - samples[n].tau).cwiseAbs2();
    e.peak_Nm = std::max(e.peak_Nm, samples[n].tau.cwiseAbs().maxCoeff());
  }
  const double count = static_cast<double>(samples.size());
  e.rms_Nm = (sum2 / count).cwiseSqrt();
  const double all = std::sqrt(sum2.sum() / (3 * count));
  e.pct_of_peak = e.peak_Nm > 0 ? 100.0 * all / e.peak_Nm : 0.0;
  return e;
}

model::Parameters<double> parameters_from(const ParamVector& phi,
                                          const model::Parameters<double>& nominal,
                                          std::string& why) {
  model::Parameters<double> p = nominal;
  why.clear();
  auto note = [&](const std::string& s) {
    if (why.empty() && !s.empty()) why = s;
  };
  auto body_from = [&](model::RigidBody<double>& b, int offset, const std::string& name) {
    const Eigen::Matrix3d io = body_inertia_o(phi, offset);
    b.mass = consistent_mass(io, phi.segment<3>(offset + 6), b.mass);
    const Vec3d c = phi.segment<3>(offset + 6) / b.mass;
    b.com = c;
    b.inertia = io - b.mass * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose());
    note(check_inertia(b.inertia, name));
  };
  for (std::size_t i = 0; i < 3; ++i) {
    const int n = static_cast<int>(i);
    const std::string no = std::to_string(n + 1);
    model::RigidBody<double>& pr = p.proximal[i];
    const double sigma = model::motor_turn_sign<double>(n);
    const int o = kProximalOffset + kProximalParams * n;
    const Vec3d c = phi.segment<3>(o + 1) / pr.mass;  // spin frame
    pr.com = Vec3d(sigma * c(0), c(1), sigma * c(2));
    // The link's inertia about its axis and the rotor's act on the same thetaddot_i (through
    // 1 / (n eta) and n): the link keeps its nominal inertia about its centre of mass and the
    // rotor takes what the fitted sum leaves, J = (Ixx_O - Ixx_O(link)) / (n^2 eta) more.
    const double link_axial = pr.inertia(0, 0) + pr.mass * (c(1) * c(1) + c(2) * c(2));
    note(check_inertia(pr.inertia, "proximal_" + no));
    body_from(p.distal[i], kDistalOffset + kBodyParams * n, "distal_" + no);
    model::Drive<double>& d = p.drive[i];
    const int od = kDriveOffset + kDriveParams * n;
    d.rotor_inertia =
        phi(od) + (phi(o) - link_axial) / (d.gear_ratio * d.gear_ratio * d.gear_efficiency);
    d.viscous = phi(od + 1);
    d.coulomb = phi(od + 2);
    if (!(d.rotor_inertia > 0))
      note(fmt::format("drive_{}: rotor inertia {:.3g} kg m^2 not positive", no, d.rotor_inertia));
    if (d.viscous < 0)
      note(fmt::format("drive_{}: viscous friction {:.3g} N m s/rad negative", no, d.viscous));
    if (d.coulomb < 0)
      note(fmt::format("drive_{}: Coulomb friction {:.3g} N m negative", no, d.coulomb));
  }
  p.platform.mass += p.payload.mass;
  p.payload = model::RigidBody<double>{};
  body_from(p.platform, kPlatformOffset, "platform");
  return p;
}

FitResult fit_parameters(const BaseParameters& b, const std::vector<Sample>& all,
                         const model::Parameters<double>& nominal, const FitOptions& o) {
  // Each slow axis's row is left out (zero row); a sample with all three slow is dropped.
  std::vector<Sample> samples;
  std::vector<std::array<bool, 3>> keep_row;
  for (const Sample& s : all) {
    std::array<bool, 3> k{};
    for (int i = 0; i < 3; ++i)
      k[static_cast<std::size_t>(i)] = std::abs(s.x.thetadot(i)) >= o.min_speed;
    if (!k[0] && !k[1] && !k[2]) continue;
    samples.push_back(s);
    keep_row.push_back(k);
  }
  const int r = b.rank;
  if (o.bandwidth_hz > 0 && o.min_speed > 0)
    throw std::invalid_argument("fit: min_speed and bandwidth_hz exclude each other");
  auto n = static_cast<Eigen::Index>(samples.size());
  if (3 * n < 2 * r || n == 0)
    throw std::invalid_argument(fmt::format("{} samples are too few for {} base parameters", n, r));
  const ParamVector phi0 = parameter_vector(nominal);
  Eigen::MatrixXd y(3 * n, r);
  Eigen::VectorXd t(3 * n);
  Eigen::MatrixXd full(3, kParameterCount);
  for (Eigen::Index s = 0; s < n; ++s) {
    const Sample& smp = samples[static_cast<std::size_t>(s)];
    full = rows_for(smp.x, b.known, phi0);
    for (int k = 0; k < r; ++k)
      y.block<3, 1>(3 * s, k) = full.col(b.base[static_cast<std::size_t>(k)]);
    t.segment<3>(3 * s) = smp.tau;
    for (int i = 0; i < 3; ++i) {
      if (keep_row[static_cast<std::size_t>(s)][static_cast<std::size_t>(i)]) continue;
      y.row(3 * s + i).setZero();
      t(3 * s + i) = 0;
    }
  }
  if (o.bandwidth_hz > 0) {
    std::vector<double> times;
    for (const Sample& smp : samples) times.push_back(smp.t);
    BandLimitedRows f = band_limit(y, t, times, o.bandwidth_hz);
    n = static_cast<Eigen::Index>(f.t.size());
    if (3 * n < 2 * r)
      throw std::invalid_argument(
          fmt::format("{} band-limited samples are too few for {} base parameters", n, r));
    y = std::move(f.y);
    t = std::move(f.tau);
    keep_row.assign(static_cast<std::size_t>(n), {true, true, true});
  }
  Eigen::VectorXd col_scale(r);
  for (int k = 0; k < r; ++k) col_scale(k) = b.scale(b.base[static_cast<std::size_t>(k)]);

  const Eigen::VectorXd beta0 = b.T * phi0;
  FitResult out;
  out.samples = static_cast<std::size_t>(n);
  out.condition = column_normalised_condition(y);
  std::vector<int> free;
  for (int k = 0; k < r; ++k) free.push_back(k);
  Eigen::VectorXd w = Eigen::VectorXd::Ones(3 * n);
  Eigen::VectorXd beta;
  for (;;) {
    // Pass 1 (unweighted), residual per axis, pass 2 weighted by 1 / sigma_i.
    beta = solve_on(y, t, free, col_scale, beta0, kFirstPassSigma);
    const Eigen::VectorXd res = t - y * beta;
    for (int i = 0; i < 3; ++i) {
      double rows = 0;
      for (const auto& k : keep_row) rows += k[static_cast<std::size_t>(i)] ? 1.0 : 0.0;
      const double dof = std::max(1.0, rows - static_cast<double>(free.size()) / 3.0);
      double s2 = 0;
      for (Eigen::Index s = 0; s < n; ++s) s2 += res(3 * s + i) * res(3 * s + i);
      out.sigma(i) = std::max(std::sqrt(s2 / dof), 1e-12);
    }
    for (Eigen::Index s = 0; s < n; ++s) w.segment<3>(3 * s) = out.sigma.cwiseInverse();
    beta = solve_on(w.asDiagonal() * y, w.cwiseProduct(t), free, col_scale, beta0, 1.0);
    std::vector<int> keep;
    bool fixed = false;
    for (int k : free) {
      if (is_friction(b.base[static_cast<std::size_t>(k)]) && beta(k) < 0) {
        fixed = true;
        continue;
      }
      keep.push_back(k);
    }
    if (!fixed) break;
    free = keep;
  }
  // Standard deviations on the weighted rows (unit variance after weighting).
  out.beta = beta;
  out.beta_std = Eigen::VectorXd::Zero(r);
  {
    Eigen::MatrixXd a(3 * n, static_cast<Eigen::Index>(free.size()));
    for (std::size_t j = 0; j < free.size(); ++j)
      a.col(static_cast<Eigen::Index>(j)) = w.cwiseProduct(y.col(free[j])) * col_scale(free[j]);
    const Eigen::MatrixXd prior =
        Eigen::MatrixXd::Identity(a.cols(), a.cols()) / (kPriorSd * kPriorSd);
    const Eigen::MatrixXd cov =
        (a.transpose() * a + prior)
            .ldlt()
            .solve(Eigen::MatrixXd::Identity(static_cast<Eigen::Index>(free.size()),
                                             static_cast<Eigen::Index>(free.size())));
    for (std::size_t j = 0; j < free.size(); ++j)
      out.beta_std(free[j]) = std::sqrt(std::max(0.0, cov(static_cast<Eigen::Index>(j),
                                                          static_cast<Eigen::Index>(j)))) *
                              col_scale(free[j]);
  }
  // The full phi nearest phi0 (scaled norm) that gives beta.
  const Eigen::MatrixXd ts = b.T * b.scale.asDiagonal();
  const auto gram = (ts * ts.transpose()).ldlt();
  auto onto_beta = [&](const ParamVector& from) -> ParamVector {
    const Eigen::VectorXd u = gram.solve(beta - b.T * from);
    return from + b.scale.asDiagonal() * (ts.transpose() * u);
  };
  out.phi = onto_beta(phi0);
  // Alternating projections between the parameter sets that give beta and the physically
  // consistent ones (both convex at fixed masses); the last step is the consistent one.
  for (int it = 0; it < 500; ++it) {
    const ParamVector c = make_consistent(out.phi, nominal);
    if ((b.scale.cwiseInverse().asDiagonal() * (c - out.phi)).norm() < 1e-12) break;
    out.phi = onto_beta(c);
  }
  out.phi = make_consistent(out.phi, nominal);
  out.parameters = parameters_from(out.phi, nominal, out.inconsistency);
  out.phi = parameter_vector(out.parameters);
  return out;
}

}  // namespace hip::identify
