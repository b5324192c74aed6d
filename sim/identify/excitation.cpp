// sim/identify/excitation.cpp: see excitation.hpp.
#include "sim/identify/excitation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include "firmware/model/inverse_dynamics.hpp"

namespace hip::identify {
namespace {

constexpr int kGrid = 1000;  // samples per period for the limit checks (10 ms at T = 10 s)

void close_first_harmonic(Excitation& e) {
  for (int j = 0; j < 3; ++j) {
    double sa = 0, sb = 0;
    for (int l = 2; l <= e.harmonics(); ++l) {
      sa += e.a(j, l - 1);
      sb += l * e.b(j, l - 1);
    }
    e.a(j, 0) = -sa;
    e.b(j, 0) = -sb;
  }
}

double axis_room(const model::WorkspaceLimits<double>& w, int j, double q0) {
  const double lo[3] = {w.alpha_min, w.beta_min, w.gamma_min};
  const double hi[3] = {w.alpha_max, w.beta_max, w.gamma_max};
  return std::min(q0 - lo[j], hi[j] - q0);
}

// Scales each axis so that its largest excursion, rate or acceleration meets its limit, then
// all together until the margin and torque hold; false if that never happens.
bool fit_into_limits(Excitation& e, const ExcitationLimits& l,
                     const model::Parameters<double>& nominal) {
  Vec3d max_q = Vec3d::Zero(), max_v = Vec3d::Zero(), max_a = Vec3d::Zero();
  Vec3d q, qd, qdd;
  for (int k = 0; k < kGrid; ++k) {
    e.sample(e.period * k / kGrid, q, qd, qdd);
    max_q = max_q.cwiseMax((q - e.q0).cwiseAbs());
    max_v = max_v.cwiseMax(qd.cwiseAbs());
    max_a = max_a.cwiseMax(qdd.cwiseAbs());
  }
  for (int j = 0; j < 3; ++j) {
    if (!(max_v(j) > 0)) return false;
    const double room = l.range_fraction * axis_room(l.workspace, j, e.q0(j));
    const double s =
        std::min({room / max_q(j), l.max_velocity / max_v(j), l.max_acceleration / max_a(j)});
    e.a.row(j) *= s;
    e.b.row(j) *= s;
  }
  for (int tries = 0; tries < 25; ++tries) {
    if (check_limits(e, l, nominal).empty()) return true;
    e.a *= 0.9;
    e.b *= 0.9;
  }
  return false;
}

}  // namespace

void Excitation::sample(double t, Vec3d& q, Vec3d& qd, Vec3d& qdd) const {
  const double w = 2 * std::numbers::pi / period;
  q = q0;
  qd.setZero();
  qdd.setZero();
  for (int l = 1; l <= harmonics(); ++l) {
    const double lw = l * w, s = std::sin(lw * t), c = std::cos(lw * t);
    for (int j = 0; j < 3; ++j) {
      const double a_ = a(j, l - 1), b_ = b(j, l - 1);
      q(j) += a_ / lw * s - b_ / lw * (c - 1);
      qd(j) += a_ * c + b_ * s;
      qdd(j) += -a_ * lw * s + b_ * lw * c;
    }
  }
}

std::string check_limits(const Excitation& e, const ExcitationLimits& l,
                         const model::Parameters<double>& nominal) {
  const model::DynamicsModel<double> d = model::make_dynamics_model(nominal);
  Vec3d q, qd, qdd;
  for (int k = 0; k < kGrid; ++k) {
    const double t = e.period * k / kGrid;
    e.sample(t, q, qd, qdd);
    for (int j = 0; j < 3; ++j) {
      const double room = l.range_fraction * axis_room(l.workspace, j, e.q0(j));
      if (std::abs(q(j) - e.q0(j)) > room * (1 + 1e-9))
        return fmt::format("axis {} leaves its range at t = {:.2f} s", j + 1, t);
      if (std::abs(qd(j)) > l.max_velocity * (1 + 1e-9))
        return fmt::format("axis {} too fast at t = {:.2f} s", j + 1, t);
      if (std::abs(qdd(j)) > l.max_acceleration * (1 + 1e-9))
        return fmt::format("axis {} accelerates too hard at t = {:.2f} s", j + 1, t);
    }
    if (model::singularity_margin(q) < l.min_margin)
      return fmt::format("singularity margin below {} at t = {:.2f} s", l.min_margin, t);
    const auto id = model::inverse_dynamics(d, q, qd, qdd);
    if (id.status != model::KinStatus::kOk)
      return fmt::format("no inverse kinematics at t = {:.2f} s", t);
    if (id.tau_motor.cwiseAbs().maxCoeff() > l.max_motor_torque)
      return fmt::format("motor torque {:.3f} N m above {:.3f} at t = {:.2f} s",
                         id.tau_motor.cwiseAbs().maxCoeff(), l.max_motor_torque, t);
  }
  return {};
}

double excitation_condition(const Excitation& e, const BaseParameters& b,
                            const model::Parameters<double>& nominal, int points) {
  Eigen::MatrixXd y(3 * points, kParameterCount);
  Vec3d q, qd, qdd;
  for (int k = 0; k < points; ++k) {
    e.sample(e.period * k / points, q, qd, qdd);
    const auto id = model::inverse_dynamics(nominal, q, qd, qdd);
    const MotorState x{id.theta, id.thetadot, id.thetaddot, q};
    y.middleRows<3>(3 * k) = regressor(x, b.known, {true, true, true});
  }
  return column_normalised_condition(base_columns(b, y));
}

Excitation optimise_excitation(const BaseParameters& b, const model::Parameters<double>& nominal,
                               const ExcitationLimits& l, const ExcitationSearch& s, double& cond) {
  std::mt19937_64 rng(s.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  auto random_coefficients = [&](Excitation& e, double sigma) {
    for (int j = 0; j < 3; ++j)
      for (int k = 1; k < s.harmonics; ++k) {
        e.a(j, k) += sigma * normal(rng);
        e.b(j, k) += sigma * normal(rng);
      }
    close_first_harmonic(e);
  };
  Excitation best;
  cond = INFINITY;
  Excitation e;
  e.period = s.period;
  e.a = Eigen::MatrixXd::Zero(3, s.harmonics);
  e.b = Eigen::MatrixXd::Zero(3, s.harmonics);
  for (int c = 0; c < s.candidates; ++c) {
    Excitation trial = e;
    random_coefficients(trial, 1.0);
    if (!fit_into_limits(trial, l, nominal)) continue;
    const double k = excitation_condition(trial, b, nominal);
    if (k < cond) {
      cond = k;
      best = trial;
    }
  }
  if (!std::isfinite(cond)) throw std::runtime_error("no excitation candidate fits the limits");
  for (int r = 0; r < s.refinements; ++r) {
    Excitation trial = best;
    const double typical = best.a.cwiseAbs().mean() + best.b.cwiseAbs().mean();
    random_coefficients(trial, 0.15 * typical);
    if (!fit_into_limits(trial, l, nominal)) continue;
    const double k = excitation_condition(trial, b, nominal);
    if (k < cond) {
      cond = k;
      best = trial;
    }
  }
  return best;
}

std::string table_text(const Excitation& e, double dt, int periods) {
  std::string s = "t,alpha,beta,gamma\n";
  const int rows = static_cast<int>(std::lround(periods * e.period / dt));
  Vec3d q, qd, qdd;
  for (int k = 0; k <= rows; ++k) {
    const double t = k * dt;
    e.sample(t, q, qd, qdd);
    s += fmt::format("{:.6f},{:.17g},{:.17g},{:.17g}\n", t, q(0), q(1), q(2));
  }
  return s;
}

}  // namespace hip::identify
