// sim/identify/recording.cpp: see recording.hpp.
#include "sim/identify/recording.hpp"

#include <fmt/format.h>

#include <Eigen/QR>
#include <algorithm>
#include <stdexcept>

namespace hip::identify {
namespace {

// Rows 0, 1, 2: the weights that give the value, first and second derivative (per sample step,
// per step^2) at the window's centre of the least-squares cubic.
Eigen::Matrix<double, 3, Eigen::Dynamic> savitzky_golay(int m) {
  const int w = 2 * m + 1;
  Eigen::MatrixXd v(w, 4);
  for (int k = 0; k < w; ++k) {
    const double x = k - m;
    v.row(k) << 1, x, x * x, x * x * x;
  }
  // Coefficients c = (V^T V)^-1 V^T y: value c0, derivative c1, second derivative 2 c2.
  const Eigen::MatrixXd pinv = (v.transpose() * v).ldlt().solve(v.transpose());
  Eigen::Matrix<double, 3, Eigen::Dynamic> out(3, w);
  out.row(0) = pinv.row(0);
  out.row(1) = pinv.row(1);
  out.row(2) = 2.0 * pinv.row(2);
  return out;
}

}  // namespace

std::vector<Sample> prepare_samples(const Recording& r, const FilterOptions& o) {
  const std::size_t n = r.t.size();
  if (r.theta.size() != n || r.tau.size() != n)
    throw std::invalid_argument(
        fmt::format("recording: {} times, {} angle rows and {} torque rows differ", n,
                    r.theta.size(), r.tau.size()));
  const int m = o.half_window;
  if (m < 2 || o.decimate < 1)
    throw std::invalid_argument("recording: filter window below 2 samples or decimation below 1");
  if (n < static_cast<std::size_t>(4 * m + 2))
    throw std::invalid_argument(
        fmt::format("recording: {} rows are too few for a {}-sample filter window", n, 2 * m + 1));
  std::vector<double> dt(n - 1);
  for (std::size_t k = 1; k < n; ++k) {
    dt[k - 1] = r.t[k] - r.t[k - 1];
    if (!(dt[k - 1] > 0))
      throw std::invalid_argument(
          fmt::format("recording: time does not increase at row {}", k + 1));
  }
  std::vector<double> sorted = dt;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2),
                   sorted.end());
  const double h = sorted[sorted.size() / 2];
  for (std::size_t k = 0; k < dt.size(); ++k)
    if (dt[k] > 1.5 * h)
      throw std::invalid_argument(
          fmt::format("recording: a gap of {:.3f} ms at row {} (the period is {:.3f} ms)",
                      dt[k] * 1e3, k + 2, h * 1e3));
  const Eigen::Matrix<double, 3, Eigen::Dynamic> sg = savitzky_golay(m);
  std::vector<Sample> out;
  Vec3d q_guess = Vec3d::Zero();
  for (std::size_t c = static_cast<std::size_t>(m); c + static_cast<std::size_t>(m) < n;
       c += static_cast<std::size_t>(o.decimate)) {
    Sample s;
    s.t = r.t[c];
    for (int k = -m; k <= m; ++k) {
      const std::size_t j = c + static_cast<std::size_t>(k + m) - static_cast<std::size_t>(m);
      const double w0 = sg(0, k + m), w1 = sg(1, k + m), w2 = sg(2, k + m);
      s.x.theta += w0 * r.theta[j];
      s.x.thetadot += w1 * r.theta[j];
      s.x.thetaddot += w2 * r.theta[j];
      s.tau += w0 * r.tau[j];
    }
    s.x.thetadot /= h;
    s.x.thetaddot /= h * h;
    if (!pose_of(s.x.theta, q_guess, s.x.q))
      throw std::invalid_argument(
          fmt::format("recording: the angles at row {} close no pose of the mechanism", c + 1));
    q_guess = s.x.q;
    out.push_back(s);
  }
  return out;
}

}  // namespace hip::identify
