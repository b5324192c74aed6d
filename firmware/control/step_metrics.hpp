// firmware/control/step_metrics.hpp: the figures of one motor's step response, the measurement
// behind the tuning procedure (model/gain_bounds.hpp gives the gains a bandwidth implies). One
// implementation for the lockstep run (sim/runner/step_response.hpp) and the bench's
// `hipctl step` (host_tools/hipctl/step_command.cpp); it reads a record and allocates nothing.
//
// Figures, against the commanded step A (y = theta - theta_before, t from the step):
//   rise time       10 % to 90 % of A, first crossings
//   overshoot       (max y - A) / A in percent (0 if y never passes A)
//   settling time   after the step, the last time |y - A| > the band: 2 % of |A| or `min_band`
//                   (one encoder count: the loop holds to a count, not finer), whichever is larger;
//                   settled: inside the band for at least the last 10 % of the record
//   steady state    A - mean of y over the last 10 % of the record
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <span>

namespace hip::control {

struct StepMetrics {
  double rise_time_s = 0;
  double overshoot_pct = 0;
  double settling_time_s = 0;
  bool settled = false;
  double steady_state_error = 0;  // rad, commanded minus final
};

inline StepMetrics step_metrics(std::span<const double> t, std::span<const double> y, double a,
                                double min_band = 0) noexcept {
  StepMetrics m;
  const std::size_t n = std::min(t.size(), y.size());
  if (n < 10 || a == 0) return m;
  const double s = a > 0 ? 1.0 : -1.0;  // work on s * y, a rising response
  const double amp = std::abs(a);
  double t10 = -1, t90 = -1, peak = -1e300;
  for (std::size_t k = 0; k < n; ++k) {
    const double v = s * y[k];
    if (t10 < 0 && v >= 0.1 * amp) t10 = t[k];
    if (t90 < 0 && v >= 0.9 * amp) t90 = t[k];
    peak = std::max(peak, v);
  }
  m.rise_time_s = (t10 >= 0 && t90 >= 0) ? t90 - t10 : NAN;
  m.overshoot_pct = std::max(0.0, (peak - amp) / amp * 100.0);
  const std::size_t tail = n - std::max<std::size_t>(1, n / 10);
  std::size_t last_out = 0;
  bool any_out = false;
  for (std::size_t k = 0; k < n; ++k) {
    if (std::abs(s * y[k] - amp) > std::max(0.02 * amp, min_band)) {
      last_out = k;
      any_out = true;
    }
  }
  m.settled = !any_out || last_out < tail;
  m.settling_time_s = any_out ? t[std::min(last_out + 1, n - 1)] : 0.0;
  double mean = 0;
  for (std::size_t k = tail; k < n; ++k) mean += y[k];
  mean /= static_cast<double>(n - tail);
  m.steady_state_error = a - mean;
  return m;
}

}  // namespace hip::control
