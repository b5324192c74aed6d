// host_tools/hipctl/rig_run_alignment.cpp: see rig_run_alignment.hpp.
#include "host_tools/hipctl/rig_run_alignment.hpp"

#include <fmt/core.h>

#include <cmath>
#include <limits>

#include "firmware/model/kinematics.hpp"
#include "host_tools/hipctl/cli_error.hpp"

namespace hip::tools {

RigRun on_cycle_grid(const RigRun& run, std::size_t& filled) {
  RigRun g;
  std::int64_t prev = -1;
  for (std::size_t i = 0; i < run.t.size(); ++i) {
    std::int64_t k = std::llround(run.t[i] * 1e3);
    if (k <= prev) k = prev + 1;  // a late cycle's start rounded onto the next one's
    if (prev >= 0 && k - prev - 1 > kMaxFilledCycles)
      throw Failure(fmt::format(
          "identify: the controller missed {} cycles during the run (at {:.3f} s of the capture): "
          "a stall; run it again",
          k - prev - 1, run.t[i]));
    for (std::int64_t m = prev + 1; prev >= 0 && m < k; ++m) {
      const double w = double(m - prev) / double(k - prev);
      g.theta.push_back(run.theta[i - 1] + w * (run.theta[i] - run.theta[i - 1]));
      if (!run.tau3.empty()) g.tau3.push_back(run.tau3[i - 1]);
      if (!run.tau.empty()) g.tau.push_back(run.tau[i - 1]);
      ++filled;
    }
    g.theta.push_back(run.theta[i]);
    if (!run.tau3.empty()) g.tau3.push_back(run.tau3[i]);
    if (!run.tau.empty()) g.tau.push_back(run.tau[i]);
    prev = k;
  }
  return g;
}

std::vector<Vec3d> planned_theta(const identify::Excitation& e, int periods) {
  std::vector<Vec3d> plan;
  const auto n = static_cast<std::size_t>(std::lround(e.period * periods * 1e3));
  for (std::size_t i = 0; i < n; ++i) {
    Vec3d q, qd, qdd;
    e.sample(1e-3 * static_cast<double>(i), q, qd, qdd);
    const model::IkResult<double> ik = model::inverse_kinematics<double>(q);
    if (ik.status != model::KinStatus::kOk)
      throw Failure(fmt::format("identify: the excitation leaves the kinematics' reach at {:.3f} s",
                                1e-3 * static_cast<double>(i)));
    plan.push_back(ik.theta);
  }
  return plan;
}

std::size_t excitation_start(const std::vector<Vec3d>& theta, const std::vector<Vec3d>& plan,
                             double& rms) {
  const std::size_t n = plan.size();
  double best = std::numeric_limits<double>::infinity();
  std::size_t at = 0;
  for (std::size_t d = 0; d + n <= theta.size(); ++d) {
    double sq = 0;
    for (std::size_t i = 0; i < n && sq < best; ++i) sq += (theta[d + i] - plan[i]).squaredNorm();
    if (sq < best) {
      best = sq;
      at = d;
    }
  }
  rms = std::sqrt(best / static_cast<double>(3 * n));
  if (!(rms <= kPlanAgree))
    throw Failure(fmt::format(
        "identify: no stretch of the capture follows the excitation: the nearest differs from the "
        "planned motor angles by {:.2e} rad RMS (more than {:.0e})",
        rms, kPlanAgree));
  return at;
}

void keep_excitation(const std::vector<Vec3d>& theta, const std::vector<Vec3d>& tau, std::size_t at,
                     std::size_t n, identify::Recording& r) {
  for (std::size_t i = 0; i < n; ++i) {
    r.t.push_back(1e-3 * static_cast<double>(i));
    r.theta.push_back(theta[at + i]);
    r.tau.push_back(tau[at + i]);
  }
}

int align(const RigRun& a, const RigRun& b) {
  int best = 0;
  double best_err = std::numeric_limits<double>::infinity();
  const int n = static_cast<int>(a.theta.size());
  for (int d = -kMaxShift; d <= kMaxShift; ++d) {
    double err = 0;
    int count = 0;
    for (int i = std::max(0, -d); i < n && i + d < static_cast<int>(b.theta.size()); ++i, ++count)
      err += (a.theta[static_cast<std::size_t>(i)] - b.theta[static_cast<std::size_t>(i + d)])
                 .squaredNorm();
    if (count > n / 2 && err / count < best_err) {
      best_err = err / count;
      best = d;
    }
  }
  return best;
}

}  // namespace hip::tools
