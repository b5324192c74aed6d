// tests/identify/bench_identify.cpp: the identification's cost and conditioning on this machine.
// A 1 kHz recording of the optimised excitation is synthesised from the model (angles quantised
// to the encoder's counts, the model's motor torques plus 1 mN m of noise), then timed: the
// base-parameter search, the excitation design, the filter and the fit (the figure the issue
// asks for: "fit only" is prepare + fit). Prints the figures; never fails on timing (ctest label
// bench runs a short form).
//   bench_identify [--repeat N]   repeat the fit N times (default 5) and report the median
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "firmware/model/default_parameters.hpp"
#include "firmware/model/inverse_dynamics.hpp"
#include "sim/identify/base_parameters.hpp"
#include "sim/identify/excitation.hpp"
#include "sim/identify/fit.hpp"
#include "sim/identify/recording.hpp"

using namespace hip::identify;

namespace {
double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

int main(int argc, char** argv) {
  int repeat = 5;
  for (int i = 1; i + 1 < argc; ++i)
    if (std::strcmp(argv[i], "--repeat") == 0) repeat = std::max(1, std::atoi(argv[i + 1]));
  const auto nominal = hip::model::default_parameters<double>();
  using Clock = std::chrono::steady_clock;

  auto t0 = Clock::now();
  const BaseParameters b = find_base_parameters(nominal);
  const double base_s = since(t0);

  t0 = Clock::now();
  double cond = 0;
  const Excitation e =
      optimise_excitation(b, nominal, ExcitationLimits{}, ExcitationSearch{}, cond);
  const double design_s = since(t0);

  Recording r;
  std::mt19937_64 rng(1);
  std::normal_distribution<double> noise(0.0, 1e-3);
  const double per_rad = nominal.encoder.counts_per_turn / (2 * std::numbers::pi);
  const auto d = hip::model::make_dynamics_model(nominal);
  for (int k = 0; k <= static_cast<int>(e.period * 1000); ++k) {
    const double t = 1e-3 * k;
    Vec3d q, qd, qdd;
    e.sample(t, q, qd, qdd);
    const auto id = hip::model::inverse_dynamics(d, q, qd, qdd);
    r.t.push_back(t);
    r.theta.push_back((id.theta * per_rad).array().round().matrix() / per_rad);
    r.tau.push_back(id.tau_motor + Vec3d(noise(rng), noise(rng), noise(rng)));
  }
  std::vector<double> times;
  FitResult f;
  std::size_t n = 0;
  for (int i = 0; i < repeat; ++i) {
    t0 = Clock::now();
    const std::vector<Sample> s = prepare_samples(r);
    f = fit_parameters(b, s, nominal);
    times.push_back(since(t0));
    n = s.size();
  }
  std::sort(times.begin(), times.end());
  std::printf(
      "identify bench: %d base parameters of %d; base-parameter search %.3f s; excitation design "
      "%.3f s "
      "(period %.1f s, %d harmonics)\n",
      b.rank, kParameterCount, base_s, design_s, e.period, e.harmonics());
  std::printf(
      "identify bench: regressor condition (columns normalised) planned %.1f, at the %zu filtered "
      "samples %.1f\n",
      cond, n, f.condition);
  std::printf(
      "identify bench: fit of a %zu-row 1 kHz recording (filter + weighted least squares + "
      "consistency): "
      "median %.4f s, min %.4f s over %d\n",
      r.t.size(), times[times.size() / 2], times.front(), repeat);
  std::printf("identify bench: residual sigma %.3g %.3g %.3g N m, consistent: %s\n", f.sigma(0),
              f.sigma(1), f.sigma(2), f.inconsistency.empty() ? "yes" : f.inconsistency.c_str());
  return 0;
}
