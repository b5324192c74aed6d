// tests/model/test_homing_parameters.cpp: the stops and homing settings (firmware/model/
// homing_parameters.hpp): the box of joint angles the default stops leave is singularity-free
// (so one chain driven to its stop with the others held cannot reach a singularity), the paper
// trajectory stays inside it, the reference angle of each method, and the [stops] / [homing]
// tables of the parameter file with their one-line errors.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "firmware/control/trajectory_paper.hpp"
#include "firmware/model/homing_parameters.hpp"
#include "firmware/model/kinematics.hpp"
#include "firmware/model/params_toml.hpp"
#include "firmware/model/workspace.hpp"

namespace hip::model {
namespace {

TEST(HomingParameters, StopBoxIsSingularityFree) {
  const StopParameters<double> s{};
  constexpr int kSteps = 14;
  double worst = 1e9;
  int poses = 0;
  for (int a = 0; a <= kSteps; ++a)
    for (int b = 0; b <= kSteps; ++b)
      for (int c = 0; c <= kSteps; ++c) {
        Vec3<double> th;
        const int k[3] = {a, b, c};
        for (int i = 0; i < 3; ++i)
          th(i) = s.lower[static_cast<std::size_t>(i)] +
                  (s.upper[static_cast<std::size_t>(i)] - s.lower[static_cast<std::size_t>(i)]) *
                      k[i] / kSteps;
        const auto fk = forward_kinematics<double>(th, Vec3<double>::Zero(), 50);
        ASSERT_EQ(fk.status, KinStatus::kOk) << th.transpose();
        const auto j = jacobians<double>(th, fk.q);
        worst = std::min({worst, j.a_margin, j.b_margin});
        ++poses;
      }
  EXPECT_EQ(poses, 15 * 15 * 15);
  // Measured: 0.18 at the box's corners; the controller's threshold is 0.1.
  EXPECT_NEAR(worst, 0.180, 0.005);
  EXPECT_GT(worst, kDefaultMarginThreshold<double>);
}

TEST(HomingParameters, PaperTrajectoryStaysInsideTheStops) {
  const StopParameters<double> s{};
  for (double t = 0; t <= control::kPaperTrajectoryDuration<double>; t += 1e-3) {
    const auto ik = inverse_kinematics<double>(control::paper_trajectory<double>(t).q);
    for (int i = 0; i < 3; ++i) {
      EXPECT_LT(ik.theta(i), s.upper[static_cast<std::size_t>(i)] - 0.1);
      EXPECT_GT(ik.theta(i), s.lower[static_cast<std::size_t>(i)] + 0.1);
    }
  }
}

TEST(HomingParameters, ReferenceAngleOfEachMethod) {
  HomingParameters<double> h;
  h.method = -1;  // the first index below the upper stop: 0.35 rad on axis 0 (direct drive)
  EXPECT_DOUBLE_EQ(homing_reference_angle(h, 0, 1.0), 0.35);
  // With a gear of 10 the index repeats every 0.628 rad of the link: the one just below 0.7.
  EXPECT_NEAR(homing_reference_angle(h, 0, 10.0), (0.35 + 6.283185307179586) / 10.0, 1e-12);
  h.method = -2;  // the first above the lower stop
  EXPECT_DOUBLE_EQ(homing_reference_angle(h, 1, 1.0), 0.45);
  h.method = -3;
  EXPECT_DOUBLE_EQ(homing_reference_angle(h, 2, 1.0), 0.7);
  h.method = -4;
  EXPECT_DOUBLE_EQ(homing_reference_angle(h, 2, 1.0), -0.7);
  h.method = 37;
  EXPECT_DOUBLE_EQ(homing_reference_angle(h, 2, 1.0), 0.0);
}

TEST(HomingParameters, TomlTablesAndDefaults) {
  const auto h = parse_homing_parameters(
      "[stops]\nupper = [0.6, 0.65, 0.7]\n[homing]\nmethod = -3\ncurrent_threshold = 8\n",
      "t.toml");
  EXPECT_EQ(h.method, -3);
  EXPECT_DOUBLE_EQ(h.current_threshold, 8.0);
  EXPECT_DOUBLE_EQ(h.stops.upper[1], 0.65);
  EXPECT_DOUBLE_EQ(h.stops.lower[1], -0.7);  // default kept
  EXPECT_DOUBLE_EQ(h.zero_speed, HomingParameters<double>{}.zero_speed);
  // The Parameters loader accepts the tables (and checks them).
  EXPECT_NO_THROW(parse_parameters("[homing]\nmethod = -1\n", "t.toml"));
}

TEST(HomingParameters, TomlErrorsNameTheKey) {
  const auto error = [](const std::string& text) {
    try {
      (void)parse_parameters(text, "t.toml");
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error("[homing]\nmethod = 7\n"),
            "t.toml: homing.method: must be -1, -2, -3, -4 or 37 (got 7)");
  EXPECT_EQ(error("[homing]\nspeed = 1\n"), "t.toml: homing.speed: unknown key");
  EXPECT_EQ(error("[homing]\ncurrent_threshold = 0\n"),
            "t.toml: homing.current_threshold: must be positive (got 0.0)");
  EXPECT_EQ(error("[stops]\nlower = [0.8, 0, 0]\n"),
            "t.toml: stops.lower[0]: must be below stops.upper");
  EXPECT_EQ(error("[stops]\nupper = [1, 2]\n"), "t.toml: stops.upper: expected 3 elements, got 2");
}

}  // namespace
}  // namespace hip::model
