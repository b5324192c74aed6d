// tests/model/test_workspace.cpp: the Table 1 mapping, the limit check and the numerical
// singularity-free workspace against Table 1.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "firmware/model/rotation.hpp"
#include "firmware/model/workspace.hpp"
#include "firmware/model/workspace_map.hpp"

namespace hip::model {
namespace {

Vec3<double> foot(const Vec3<double>& q) { return rotation(q) * Vec3<double>(0, 0, -1); }

TEST(Workspace, MappingMovesTheLegAsTheAnatomicalNamesSay) {
  const double a = deg(30.0);
  EXPECT_GT(foot(Vec3<double>(0, -a, 0))(0), 0.4);   // flexion: foot forward (+x)
  EXPECT_LT(foot(Vec3<double>(0, a, 0))(0), -0.4);   // extension: backward
  EXPECT_LT(foot(Vec3<double>(0, 0, -a))(1), -0.4);  // right-hip abduction: outward (-y)
  EXPECT_GT(foot(Vec3<double>(0, 0, a))(1), 0.4);    // adduction: across the midline
  // Rotation about the leg axis leaves the foot where it is.
  EXPECT_LT((foot(Vec3<double>(a, 0, 0)) - Vec3<double>(0, 0, -1)).norm(), 1e-15);
}

TEST(Workspace, WithinLimitsFollowsTable1) {
  const WorkspaceLimits<double> l;
  EXPECT_TRUE(within_limits(Vec3<double>::Zero().eval()));
  EXPECT_TRUE(within_limits(Vec3<double>(deg(40.0), -deg(130.0), -deg(60.0))));
  EXPECT_FALSE(within_limits(Vec3<double>(deg(40.1), 0, 0)));
  EXPECT_FALSE(within_limits(Vec3<double>(0, deg(45.1), 0)));
  EXPECT_FALSE(within_limits(Vec3<double>(0, 0, -deg(60.1))));
  EXPECT_FALSE(within_limits(Vec3<double>(0, 0, deg(45.1))));
  EXPECT_FALSE(within_limits(Vec3<double>(0, std::nan(""), 0)));
  EXPECT_NEAR(l.beta_min, -130.0 * std::numbers::pi / 180.0, 1e-15);
}

// The figures README.md quotes ("Findings about the paper").
constexpr double kReadmeReachDeg = 84.3;
constexpr double kReadmeBoxPercent = 73.0;

TEST(Workspace, ReachStopsWhereTheMarginCrossesTheThreshold) {
  const double t = kDefaultMarginThreshold<double>;
  for (int axis = 0; axis < 3; ++axis) {
    for (double dir : {-1.0, 1.0}) {
      const double r = reach_along_axis(axis, dir, t, std::numbers::pi);
      Vec3<double> q = Vec3<double>::Zero();
      q(axis) = dir * r;
      EXPECT_GE(singularity_margin(q), t);
      q(axis) = dir * (r + 1e-6);
      EXPECT_LT(singularity_margin(q), t);
      // Every single-axis motion of this orthogonal mechanism ends before 90 degrees, where a
      // platform axis lines up with its motor axis; with the controller's margin, at the reach
      // the README states.
      EXPECT_LT(r, std::numbers::pi / 2);
      EXPECT_NEAR(r * 180 / std::numbers::pi, kReadmeReachDeg, 0.05)
          << "axis " << axis << " dir " << dir;
    }
  }
}

TEST(Workspace, Table1AgainstTheSingularityFreeWorkspace) {
  const WorkspaceReport r = compute_workspace(
      WorkspaceLimits<double>{}, kDefaultMarginThreshold<double>, 41);  // as hipctl workspace
  std::printf("singularity-free workspace (margin >= %.2f, grid %d^3 over Table 1's box):\n",
              r.threshold, r.grid_points);
  for (const MotionReach& m : r.motions) {
    std::printf(
        "  %-18s claimed %6.1f deg, reachable %6.1f deg (%5.1f %%), singular at %6.1f deg\n",
        std::string(m.name).c_str(), m.claimed * 180 / std::numbers::pi,
        m.reachable * 180 / std::numbers::pi, 100 * m.fraction,
        m.singular_at * 180 / std::numbers::pi);
    EXPECT_GT(m.singular_at, m.reachable);
  }
  std::printf(
      "  connected region: %.1f %% of the box; alpha %.1f..%.1f, beta %.1f..%.1f, gamma %.1f..%.1f "
      "deg\n",
      100 * r.box_fraction, r.region_min(0) * 180 / std::numbers::pi,
      r.region_max(0) * 180 / std::numbers::pi, r.region_min(1) * 180 / std::numbers::pi,
      r.region_max(1) * 180 / std::numbers::pi, r.region_min(2) * 180 / std::numbers::pi,
      r.region_max(2) * 180 / std::numbers::pi);
  // Table 1's 130 degree flexion needs a platform axis past its motor axis: not reachable.
  EXPECT_LT(r.motions[0].fraction, 1.0);
  EXPECT_LT(r.motions[0].singular_at, r.motions[0].claimed);
  EXPECT_FALSE(r.table1_fully_reachable());
  EXPECT_NEAR(100 * r.box_fraction, kReadmeBoxPercent, 0.5);  // the README's figure
  // Home is inside, with margin 1.
  EXPECT_LE(r.region_min.maxCoeff(), 0.0);
  EXPECT_GE(r.region_max.minCoeff(), 0.0);
}

TEST(Workspace, MarginIsZeroAtASingularPose) {
  EXPECT_EQ(singularity_margin(Vec3<double>(0, std::numbers::pi / 2, 0)), 0.0);
  EXPECT_NEAR(singularity_margin(Vec3<double>::Zero().eval()), 1.0, 1e-15);
}

}  // namespace
}  // namespace hip::model
