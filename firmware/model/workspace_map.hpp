// firmware/model/workspace_map.hpp: the numerical singularity-free workspace of the mechanism
// against Table 1 (host only: it allocates a grid; the MCU uses workspace.hpp).
//
// Two measures, both on the home branch and with the margin of workspace.hpp:
//  1. For each of Table 1's six motions, the reach along that single angle (others zero) by
//     continuation from home: step outwards until the margin falls below the threshold, then
//     bisect the crossing to 1e-9 rad. Reach beyond the claimed value is capped at the claim for
//     the fraction, but reported in full.
//  2. The connected region around home: a grid over Table 1's box (alpha x beta x gamma), flood
//     filled (6-neighbour) from the node nearest home through nodes whose margin is above the
//     threshold, each step also checked at its midpoint (so a singular sheet thinner than the
//     grid spacing is not jumped unless it is also thinner than half of it: pass more grid
//     points for a finer map); the fraction of the box's nodes reached, and the extent of the
//     region per angle.
// Written by hand: a flood fill and a bisection, specific to this report.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <string_view>
#include <vector>

#include "firmware/model/workspace.hpp"

namespace hip::model {

struct MotionReach {
  std::string_view name;   // "flexion", "extension", ...
  int axis = 0;            // index into q
  double direction = 1;    // sign of q(axis) for this motion
  double claimed = 0;      // rad, Table 1
  double reachable = 0;    // rad, up to the singularity threshold (may exceed claimed)
  double fraction = 0;     // min(1, reachable / claimed)
  double singular_at = 0;  // rad, where the margin reaches zero on this axis (the singularity)
};

struct WorkspaceReport {
  double threshold = 0;
  int grid_points = 0;  // per axis
  std::array<MotionReach, 6>
      motions{};            // flexion, extension, abduction, adduction, internal, external
  double box_fraction = 0;  // of Table 1's box, connected to home
  Vec3<double> region_min = Vec3<double>::Zero();  // extent of the connected region on the grid
  Vec3<double> region_max = Vec3<double>::Zero();
  bool table1_fully_reachable() const {
    for (const MotionReach& m : motions) {
      if (m.fraction < 1.0) return false;
    }
    return box_fraction >= 1.0;
  }
};

// Reach from home along q(axis) in `direction` before the margin drops below `threshold`,
// searched up to `limit` rad (continuation step `step`).
inline double reach_along_axis(int axis, double direction, double threshold, double limit,
                               double step = 1e-3) {
  auto margin_at = [&](double s) {
    Vec3<double> q = Vec3<double>::Zero();
    q(axis) = direction * s;
    return singularity_margin(q);
  };
  double lo = 0.0;
  while (lo < limit) {
    const double hi = std::min(lo + step, limit);
    if (margin_at(hi) < threshold) {
      double a = lo, b = hi;
      while (b - a > 1e-9) {
        const double m = 0.5 * (a + b);
        (margin_at(m) < threshold ? b : a) = m;
      }
      return a;
    }
    lo = hi;
  }
  return limit;
}

// Where the margin along q(axis) first touches zero: the margins are absolute values that dip to
// 0 at a singularity (the inverse kinematics switches branch there), so this is the first local
// minimum of the margin below 0.05, refined by ternary search. `limit` if there is none.
inline double singularity_along_axis(int axis, double direction, double limit, double step = 1e-3) {
  auto margin_at = [&](double s) {
    Vec3<double> q = Vec3<double>::Zero();
    q(axis) = direction * s;
    return singularity_margin(q);
  };
  double prev = margin_at(0.0);
  for (double s = step; s + step <= limit; s += step) {
    const double cur = margin_at(s);
    if (cur < 0.05 && cur <= prev && cur <= margin_at(s + step)) {
      double a = s - step, b = s + step;
      while (b - a > 1e-9) {
        const double m1 = a + (b - a) / 3, m2 = b - (b - a) / 3;
        if (margin_at(m1) < margin_at(m2)) {
          b = m2;
        } else {
          a = m1;
        }
      }
      return 0.5 * (a + b);
    }
    prev = cur;
  }
  return limit;
}

inline WorkspaceReport compute_workspace(
    const WorkspaceLimits<double>& limits = WorkspaceLimits<double>{},
    double threshold = kDefaultMarginThreshold<double>, int grid_points = 41) {
  WorkspaceReport r;
  r.threshold = threshold;
  r.grid_points = grid_points;
  const double search = std::numbers::pi;  // look past the claim to say how far it really goes
  r.motions = {MotionReach{"flexion", 1, -1.0, -limits.beta_min},
               MotionReach{"extension", 1, 1.0, limits.beta_max},
               MotionReach{"abduction", 2, -1.0, -limits.gamma_min},
               MotionReach{"adduction", 2, 1.0, limits.gamma_max},
               MotionReach{"internal rotation", 0, 1.0, limits.alpha_max},
               MotionReach{"external rotation", 0, -1.0, -limits.alpha_min}};
  for (MotionReach& m : r.motions) {
    m.reachable = reach_along_axis(m.axis, m.direction, threshold, search);
    m.fraction = m.claimed > 0 ? std::min(1.0, m.reachable / m.claimed) : 1.0;
    m.singular_at = singularity_along_axis(m.axis, m.direction, search);
  }

  const int n = grid_points < 2 ? 2 : grid_points;
  const Vec3<double> lo(limits.alpha_min, limits.beta_min, limits.gamma_min);
  const Vec3<double> hi(limits.alpha_max, limits.beta_max, limits.gamma_max);
  const Vec3<double> h = (hi - lo) / double(n - 1);
  auto node = [&](int i, int j, int k) {
    return Vec3<double>(lo(0) + i * h(0), lo(1) + j * h(1), lo(2) + k * h(2));
  };
  auto index = [&](int i, int j, int k) {
    return (std::size_t(i) * n + std::size_t(j)) * n + std::size_t(k);
  };
  std::vector<char> state(std::size_t(n) * n * n, 0);  // 0 unknown, 1 reached, 2 blocked
  std::vector<std::array<int, 3>> stack;
  std::array<int, 3> start{};
  for (int a = 0; a < 3; ++a) {
    const int s = int(std::lround(-lo(a) / h(a)));
    start[std::size_t(a)] = std::clamp(s, 0, n - 1);
  }
  std::size_t reached = 0;
  r.region_min = Vec3<double>::Constant(1e9);
  r.region_max = Vec3<double>::Constant(-1e9);
  auto visit = [&](const std::array<int, 3>& c, const Vec3<double>& from) {
    char& st = state[index(c[0], c[1], c[2])];
    if (st != 0) return;
    const Vec3<double> q = node(c[0], c[1], c[2]);
    if (singularity_margin(q) < threshold) {
      st = 2;
      return;
    }
    if (singularity_margin(Vec3<double>((q + from) / 2)) < threshold)
      return;  // maybe from elsewhere
    st = 1;
    ++reached;
    r.region_min = r.region_min.cwiseMin(q);
    r.region_max = r.region_max.cwiseMax(q);
    stack.push_back(c);
  };
  visit(start, node(start[0], start[1], start[2]));
  while (!stack.empty()) {
    const std::array<int, 3> c = stack.back();
    stack.pop_back();
    for (int a = 0; a < 3; ++a) {
      for (int d : {-1, 1}) {
        std::array<int, 3> nb = c;
        nb[std::size_t(a)] += d;
        if (nb[std::size_t(a)] < 0 || nb[std::size_t(a)] >= n) continue;
        visit(nb, node(c[0], c[1], c[2]));
      }
    }
  }
  r.box_fraction = double(reached) / double(state.size());
  if (reached == 0) {
    r.region_min.setZero();
    r.region_max.setZero();
  }
  return r;
}

}  // namespace hip::model
