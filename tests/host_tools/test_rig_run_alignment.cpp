// tests/host_tools/test_rig_run_alignment.cpp: host_tools/hipctl/rig_run_alignment.hpp, from a
// rig's capture to the recording `hipctl identify --bus` fits: missed cycles filled on the cycle
// grid (angles interpolated, torques held), a stall refused, the excitation found in a capture
// by its planned angles wherever the run started, a capture that is not the excitation refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "firmware/model/default_parameters.hpp"
#include "firmware/model/kinematics.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/rig_run_alignment.hpp"
#include "sim/identify/base_parameters.hpp"
#include "sim/identify/excitation.hpp"

namespace hip::tools {
namespace {

// A capture of `n` cycles with one sample missing for each cycle in `missed` (the sample after
// starts late by the missed time), angles and torques a known function of the cycle.
RigRun capture(int n, const std::vector<int>& missed) {
  RigRun r;
  for (int k = 0; k < n; ++k) {
    if (std::find(missed.begin(), missed.end(), k) != missed.end()) continue;
    r.t.push_back(1e-3 * k + 2e-5 * (k % 3));  // starts jitter by tens of microseconds
    r.theta.emplace_back(0.001 * k, -0.002 * k, 0.5);
    r.tau3.emplace_back(0.1 * k, 0, -0.1 * k);
    r.tau.push_back(0.01 * k);
  }
  return r;
}

TEST(RigRunAlignment, MissedCyclesAreFilledOnTheGrid) {
  std::size_t filled = 0;
  const RigRun g = on_cycle_grid(capture(20, {5, 6, 7, 12}), filled);
  EXPECT_EQ(filled, 4u);
  ASSERT_EQ(g.theta.size(), 20u);
  ASSERT_EQ(g.tau3.size(), 20u);
  ASSERT_EQ(g.tau.size(), 20u);
  for (int k = 0; k < 20; ++k) {
    EXPECT_NEAR(g.theta[static_cast<std::size_t>(k)](0), 0.001 * k, 1e-12) << k;  // interpolated
    EXPECT_NEAR(g.theta[static_cast<std::size_t>(k)](1), -0.002 * k, 1e-12) << k;
  }
  // The torque over a gap is the one before it (the drives held the last command).
  for (int k : {5, 6, 7}) EXPECT_DOUBLE_EQ(g.tau3[static_cast<std::size_t>(k)](0), 0.1 * 4);
  EXPECT_DOUBLE_EQ(g.tau[12], 0.01 * 11);
  EXPECT_DOUBLE_EQ(g.tau3[8](0), 0.1 * 8);
}

TEST(RigRunAlignment, AGapLongerThanTheFillLimitIsAStall) {
  std::vector<int> missed;
  for (int k = 10; k < 10 + kMaxFilledCycles; ++k) missed.push_back(k);
  std::size_t filled = 0;
  EXPECT_NO_THROW(on_cycle_grid(capture(40, missed), filled));
  missed.push_back(10 + kMaxFilledCycles);
  try {
    (void)on_cycle_grid(capture(40, missed), filled);
    FAIL() << "a gap of " << missed.size() << " cycles was filled";
  } catch (const Failure& e) {
    EXPECT_NE(std::string(e.what()).find("missed 11 cycles"), std::string::npos) << e.what();
  }
}

identify::Excitation test_excitation() {
  const auto nominal = model::default_parameters<double>();
  const identify::BaseParameters b = identify::find_base_parameters(nominal);
  identify::ExcitationSearch search;
  search.period = 2.0;
  search.harmonics = 2;
  double cond = 0;
  return identify::optimise_excitation(b, nominal, identify::ExcitationLimits{}, search, cond);
}

TEST(RigRunAlignment, TheExcitationIsFoundWhereTheRunStarted) {
  const identify::Excitation e = test_excitation();
  const std::vector<Vec3d> plan = planned_theta(e, 1);
  ASSERT_EQ(plan.size(), 2000u);
  // The capture: 300 cycles at rest at the start pose, the excitation with a small tracking
  // error, 200 cycles at rest.
  std::vector<Vec3d> theta(300, plan.front());
  for (std::size_t i = 0; i < plan.size(); ++i)
    theta.push_back(plan[i] + Vec3d(1e-4, -1e-4, 5e-5) * std::sin(0.01 * static_cast<double>(i)));
  theta.insert(theta.end(), 200, plan.back());
  double rms = 0;
  EXPECT_EQ(excitation_start(theta, plan, rms), 300u);
  EXPECT_GT(rms, 0);
  EXPECT_LT(rms, 1e-4);
  identify::Recording r;
  keep_excitation(theta, theta, 300, plan.size(), r);
  ASSERT_EQ(r.t.size(), plan.size());
  EXPECT_DOUBLE_EQ(r.t[1999], 1.999);
  EXPECT_EQ(r.theta[0], theta[300]);
}

TEST(RigRunAlignment, ACaptureThatIsNotTheExcitationIsRefused) {
  const identify::Excitation e = test_excitation();
  const std::vector<Vec3d> plan = planned_theta(e, 1);
  // The same motion 5 % slower: it never matches the plan within kPlanAgree.
  std::vector<Vec3d> theta;
  Vec3d q, qd, qdd;
  for (int i = 0; i < 2500; ++i) {
    e.sample(std::min(1e-3 * i / 1.05, e.period), q, qd, qdd);
    theta.push_back(model::inverse_kinematics<double>(q).theta);
  }
  double rms = 0;
  EXPECT_THROW((void)excitation_start(theta, plan, rms), Failure);
  EXPECT_GT(rms, kPlanAgree);
  // Too short to hold the excitation at all.
  theta.resize(1000);
  EXPECT_THROW((void)excitation_start(theta, plan, rms), Failure);
}

TEST(RigRunAlignment, TwoRunsAreAlignedByTheirAngles) {
  RigRun a, b;
  for (int k = 0; k < 3000; ++k) {
    const auto v = [](int i) { return Vec3d(std::sin(0.003 * i), std::cos(0.002 * i), 0.0); };
    a.theta.push_back(v(k));
    b.theta.push_back(v(k - 37));  // b started 37 cycles later
  }
  EXPECT_EQ(align(a, b), 37);
  EXPECT_EQ(align(b, a), -37);
  EXPECT_EQ(align(a, a), 0);
}

}  // namespace
}  // namespace hip::tools
