// sim/identify/band_limit.cpp: see band_limit.hpp.
#include "sim/identify/band_limit.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace hip::identify {

BandLimitedRows band_limit(const Eigen::MatrixXd& y, const Eigen::VectorXd& tau,
                           const std::vector<double>& t, double cutoff_hz) {
  const auto n = static_cast<Eigen::Index>(t.size());
  if (y.rows() != 3 * n || tau.size() != 3 * n)
    throw std::invalid_argument(
        fmt::format("band limit: {} samples, {} regressor rows and {} torques differ", n, y.rows(),
                    tau.size()));
  if (n < 3) throw std::invalid_argument("band limit: fewer than 3 samples");
  std::vector<double> dt(static_cast<std::size_t>(n - 1));
  for (std::size_t k = 0; k < dt.size(); ++k) dt[k] = t[k + 1] - t[k];
  std::vector<double> sorted = dt;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2),
                   sorted.end());
  const double h = sorted[sorted.size() / 2];
  for (std::size_t k = 0; k < dt.size(); ++k)
    if (!(dt[k] > 0 && dt[k] <= 1.5 * h))
      throw std::invalid_argument(fmt::format(
          "band limit: a step of {:.3f} ms after {:.3f} s (the samples' period is {:.3f} ms)",
          dt[k] * 1e3, t[k], h * 1e3));
  const double fs = 1.0 / h;
  if (!(cutoff_hz > 0 && cutoff_hz <= fs / 2.5))
    throw std::invalid_argument(
        fmt::format("band limit: cut-off {} Hz is not within (0, {} Hz], the sample rate over 2.5",
                    cutoff_hz, fs / 2.5));
  const auto decimate = std::max<Eigen::Index>(
      1, static_cast<Eigen::Index>(std::floor(fs / (2.5 * cutoff_hz) + 1e-9)));
  const auto half = static_cast<Eigen::Index>(std::lround(fs / cutoff_hz));
  if (n < 4 * half + 1)
    throw std::invalid_argument(
        fmt::format("band limit: {} samples ({:.2f} s) are too few for the {}-sample window of "
                    "{} Hz (at least {}: {:.2f} s)",
                    n, static_cast<double>(n - 1) * h, 2 * half + 1, cutoff_hz, 4 * half + 1,
                    static_cast<double>(4 * half) * h));
  Eigen::VectorXd w(2 * half + 1);
  for (Eigen::Index k = -half; k <= half; ++k) {
    const double x = 2 * cutoff_hz * h * static_cast<double>(k);  // sinc argument
    const double sinc = k == 0 ? 1.0 : std::sin(std::numbers::pi * x) / (std::numbers::pi * x);
    const double hann =
        0.5 *
        (1 + std::cos(std::numbers::pi * static_cast<double>(k) / static_cast<double>(half + 1)));
    w(k + half) = sinc * hann;
  }
  w /= w.sum();
  BandLimitedRows out;
  const Eigen::Index kept = (n - 2 * half - 1) / decimate + 1;
  out.y = Eigen::MatrixXd::Zero(3 * kept, y.cols());
  out.tau = Eigen::VectorXd::Zero(3 * kept);
  out.t.reserve(static_cast<std::size_t>(kept));
  for (Eigen::Index m = 0; m < kept; ++m) {
    const Eigen::Index c = half + m * decimate;
    for (Eigen::Index k = -half; k <= half; ++k) {
      const double wk = w(k + half);
      out.y.middleRows<3>(3 * m) += wk * y.middleRows<3>(3 * (c + k));
      out.tau.segment<3>(3 * m) += wk * tau.segment<3>(3 * (c + k));
    }
    out.t.push_back(t[static_cast<std::size_t>(c)]);
  }
  return out;
}

}  // namespace hip::identify
