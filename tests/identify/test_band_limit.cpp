// tests/identify/test_band_limit.cpp: the fit's parallel filtering (sim/identify/band_limit.hpp):
// the band passes, the ripple above it does not, the rows of each axis stay that axis's, the
// decimation gives 2.5 samples per cut-off period, bad series are refused; and a fit of a model's
// own torques with a closed-loop-like ripple on them (tens of hertz, as large as the lockstep
// recording's) recovers the parameters far better band-limited than from the raw rows.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "firmware/model/default_parameters.hpp"
#include "firmware/model/inverse_dynamics.hpp"
#include "firmware/model/mass_properties.hpp"
#include "sim/identify/band_limit.hpp"
#include "sim/identify/base_parameters.hpp"
#include "sim/identify/excitation.hpp"
#include "sim/identify/fit.hpp"

namespace {

using namespace hip::identify;
constexpr double kPi = std::numbers::pi;

// n samples at 200 Hz; column 0 of axis i: a slow sine (0.5 Hz) plus a fast one (33 Hz), with
// amplitudes that differ per axis; column 1: the slow sine alone; tau: column 0.
struct Series {
  Eigen::MatrixXd y;
  Eigen::VectorXd tau;
  std::vector<double> t;
};
Series series(int n) {
  Series s;
  s.y.resize(3 * n, 2);
  s.tau.resize(3 * n);
  for (int k = 0; k < n; ++k) {
    const double t = 5e-3 * k;
    s.t.push_back(t);
    for (int i = 0; i < 3; ++i) {
      const double slow = (i + 1) * std::sin(2 * kPi * 0.5 * t);
      const double fast = 0.1 * (i + 1) * std::sin(2 * kPi * 33 * t + i);
      s.y(3 * k + i, 0) = slow + fast;
      s.y(3 * k + i, 1) = slow;
      s.tau(3 * k + i) = slow + fast;
    }
  }
  return s;
}

TEST(IdentifyBandLimit, PassesTheBandRemovesTheRippleAndKeepsEachAxis) {
  const Series s = series(2000);
  const BandLimitedRows f = band_limit(s.y, s.tau, s.t, 4.0);
  // Half-window 200 Hz / 4 Hz = 50 samples dropped at each end, then every 20th (10 Hz).
  ASSERT_EQ(f.t.size(), (2000u - 101u) / 20u + 1u);
  EXPECT_NEAR(f.t.front(), 50 * 5e-3, 1e-12);
  EXPECT_NEAR(f.t[1] - f.t[0], 0.1, 1e-12);
  for (std::size_t m = 0; m < f.t.size(); ++m) {
    for (int i = 0; i < 3; ++i) {
      const auto r = static_cast<Eigen::Index>(3 * m) + i;
      const double slow = (i + 1) * std::sin(2 * kPi * 0.5 * f.t[m]);
      // The 0.5 Hz sine within 0.6 % of its amplitude (the window's gain there is 0.995: the
      // same for rows and torques, so it does not bias the fit), the 33 Hz one below 1e-5.
      EXPECT_NEAR(f.y(r, 1), slow, 6e-3 * (i + 1));
      EXPECT_NEAR(f.y(r, 0), f.y(r, 1), 1e-5 * (i + 1));
      EXPECT_EQ(f.tau(r), f.y(r, 0));
    }
  }
}

TEST(IdentifyBandLimit, RefusesBadSeries) {
  Series s = series(400);
  EXPECT_THROW(band_limit(s.y, s.tau, s.t, 90.0), std::invalid_argument);  // above 200 / 2.5 Hz
  EXPECT_THROW(band_limit(s.y, s.tau, s.t, 1.0), std::invalid_argument);   // 401-sample window
  s.t[200] += 0.1;                                                         // a gap
  for (std::size_t k = 201; k < s.t.size(); ++k) s.t[k] += 0.1;
  EXPECT_THROW(band_limit(s.y, s.tau, s.t, 4.0), std::invalid_argument);
  EXPECT_THROW(band_limit(s.y.topRows(30), s.tau, s.t, 4.0), std::invalid_argument);
}

// The model's motor torques along an excitation at 200 Hz, with a 33 Hz ripple of 20 mN m
// (random phase per axis) on the torques: the band-limited fit recovers the base parameters'
// torques; the raw rows take up the ripple.
TEST(IdentifyBandLimit, FitOfATimeSeriesIgnoresTheRipple) {
  using hip::model::Parameters;
  const Parameters<double> nominal = hip::model::default_parameters<double>();
  Parameters<double> truth = nominal;
  for (auto& b : truth.distal) hip::model::scale_mass(b, 1.2);
  hip::model::scale_mass(truth.platform, 0.8);
  for (auto& d : truth.drive) d.coulomb *= 2;
  const BaseParameters b = find_base_parameters(nominal);
  ExcitationSearch es;
  es.candidates = 6;
  es.refinements = 10;
  double cond = 0;
  const Excitation e = optimise_excitation(b, nominal, ExcitationLimits{}, es, cond);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> phase(0, 2 * kPi);
  const Vec3d ph(phase(rng), phase(rng), phase(rng));
  std::vector<Sample> samples;
  std::vector<Vec3d> exact;
  for (int k = 0; 5e-3 * k <= e.period; ++k) {
    const double t = 5e-3 * k;
    Vec3d q, qd, qdd;
    e.sample(t, q, qd, qdd);
    const auto id = hip::model::inverse_dynamics(truth, q, qd, qdd);
    Vec3d ripple;
    for (int i = 0; i < 3; ++i) ripple(i) = 0.02 * std::sin(2 * kPi * 33 * t + ph(i));
    samples.push_back(
        Sample{t, MotorState{id.theta, id.thetadot, id.thetaddot, q}, id.tau_motor + ripple});
    exact.push_back(id.tau_motor);
  }
  const FitResult band = fit_parameters(b, samples, nominal);
  const FitResult raw = fit_parameters(b, samples, nominal, FitOptions{0.0, 0.0});
  // The fitted model's torques against the truth's, without the ripple (N m RMS).
  auto error = [&](const FitResult& f) {
    const std::vector<Vec3d> p = predict(f.phi, b.known, samples);
    double sum2 = 0;
    for (std::size_t k = 0; k < p.size(); ++k) sum2 += (p[k] - exact[k]).squaredNorm();
    return std::sqrt(sum2 / (3.0 * static_cast<double>(p.size())));
  };
  std::printf("model torque error: band-limited %.4g N m, raw %.4g N m; sigma %.3g / %.3g N m\n",
              error(band), error(raw), band.sigma.maxCoeff(), raw.sigma.minCoeff());
  EXPECT_EQ(band.inconsistency, "");
  // Measured 3.7e-5 N m band-limited against 3.0e-4 raw; the raw residual is the ripple's RMS
  // (0.0141 N m), the band-limited one 0.72 mN m.
  EXPECT_LT(error(band), 5e-5);
  EXPECT_GT(error(raw), 2.5e-4);
  EXPECT_LT(band.sigma.maxCoeff(), 9e-4);
  EXPECT_GT(raw.sigma.minCoeff(), 1.3e-2);
}

}  // namespace
