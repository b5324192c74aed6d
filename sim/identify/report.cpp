// sim/identify/report.cpp: see report.hpp.
#include "sim/identify/report.hpp"

#include <fmt/format.h>

#include <cmath>

namespace hip::identify {

std::string fit_report(const BaseParameters& b, const FitResult& f,
                       const std::vector<RunError>& runs) {
  std::string s = fmt::format(
      "Identified {} base parameters from {} samples; regressor condition (columns normalised) "
      "{:.1f}\n"
      "residual sigma per axis (N m): {:.3g} {:.3g} {:.3g}\n",
      b.rank, f.samples, f.condition, f.sigma(0), f.sigma(1), f.sigma(2));
  for (const RunError& r : runs)
    s += fmt::format(
        "torque error on the {} run: {:.2f} % RMS of peak {:.4f} N m (per axis {:.3g} {:.3g} "
        "{:.3g} N m)\n",
        r.name, r.error.pct_of_peak, r.error.peak_Nm, r.error.rms_Nm(0), r.error.rms_Nm(1),
        r.error.rms_Nm(2));
  s += f.inconsistency.empty() ? "physically consistent: yes\n"
                               : "physically consistent: NO: " + f.inconsistency + "\n";
  s += fmt::format("{:>4} {:>14} {:>12} {:>8}  {}\n", "k", "value", "std", "std %",
                   "base parameter (SI units)");
  for (int k = 0; k < b.rank; ++k) {
    const double v = f.beta(k), sd = f.beta_std(k);
    s += fmt::format("{:>4} {:>14.6g} {:>12.3g} {:>8.2f}  {}\n", k + 1, v, sd,
                     v != 0 ? 100.0 * sd / std::abs(v) : 0.0, b.description(k));
  }
  return s;
}

std::string torque_csv(const std::vector<Sample>& samples, const std::vector<Vec3d>& predicted) {
  std::string s = "t,tau1,tau2,tau3,pred1,pred2,pred3\n";
  for (std::size_t n = 0; n < samples.size(); ++n) {
    const Sample& x = samples[n];
    s += fmt::format("{:.6f},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g}\n", x.t, x.tau(0), x.tau(1),
                     x.tau(2), predicted[n](0), predicted[n](1), predicted[n](2));
  }
  return s;
}

}  // namespace hip::identify
