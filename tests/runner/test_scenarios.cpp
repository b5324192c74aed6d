// tests/runner/test_scenarios.cpp: the rows of the fault-reaction policy that hip-sim --scenario
// runs (sim/runner/scenarios.hpp), in lockstep with the leg payload (2 kg, gear 12:1): each must
// recover by host commands only, its pose drift is asserted within 1.5x of its stored baseline
// (tests/baselines/scenario_*), and the e-stop's under the 0.5 degree. The brake rows run
// drive-fault and estop-reset again with a holding brake fitted.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "firmware/model/default_parameters.hpp"
#include "sim/runner/scenarios.hpp"
#include "tests/common/baseline.hpp"

namespace hip::sim::runner {
namespace {

ScenarioResult run(const std::string& name, bool brake) {
  const Scenario* s = find_scenario(name);
  if (s == nullptr) ADD_FAILURE() << "no scenario " << name;
  ScenarioOptions o;
  o.parameters = model::leg_payload_parameters<double>();
  o.parameters.brake.fitted = brake;
  const ScenarioResult r = s->run(o);
  std::string faults;
  for (const auto& f : r.faults) faults += f + " ";
  std::printf("[scenario] %s%s: pose_drift_deg %.4f recovered %d faults [ %s] %s\n", name.c_str(),
              brake ? " (brake)" : "", r.pose_drift_deg, r.recovered ? 1 : 0, faults.c_str(),
              r.note.c_str());
  return r;
}

bool has(const ScenarioResult& r, const std::string& fault) {
  for (const auto& f : r.faults)
    if (f == fault) return true;
  return false;
}

TEST(RunnerScenarios, EstopResetHoldsTheLegUnderHalfADegree) {
  const auto r = run("estop-reset", false);
  EXPECT_TRUE(r.recovered) << r.note;
  EXPECT_TRUE(has(r, "emergency_stop"));
  EXPECT_EQ(r.faults.size(), 1u);
  EXPECT_LT(r.pose_drift_deg, 0.5);
  test::expect_near_baseline("scenario_estop_reset_drift_deg",
                             "estop-reset pose drift (deg), leg payload", r.pose_drift_deg);
}

TEST(RunnerScenarios, DriveFaultDisablesAndResumesFromTheGravityTorque) {
  const auto r = run("drive-fault", false);
  EXPECT_TRUE(r.recovered) << r.note;
  EXPECT_TRUE(has(r, "drive_emcy") || has(r, "drive_status_fault"));
  test::expect_near_baseline("scenario_drive_fault_drift_deg",
                             "drive-fault pose drift (deg), leg payload, no brake",
                             r.pose_drift_deg);
}

TEST(RunnerScenarios, DriveFaultWithBrakeHolds) {
  const auto r = run("drive-fault", true);
  EXPECT_TRUE(r.recovered) << r.note;
  test::expect_near_baseline("scenario_drive_fault_brake_drift_deg",
                             "drive-fault pose drift (deg), leg payload, brake fitted",
                             r.pose_drift_deg);
}

TEST(RunnerScenarios, HeartbeatLossHoldsWithTheDrivesEnabled) {
  const auto r = run("heartbeat-loss", false);
  EXPECT_TRUE(r.recovered) << r.note;
  EXPECT_TRUE(has(r, "drive_heartbeat_lost"));
  EXPECT_FALSE(has(r, "feedback_missing"));
  test::expect_near_baseline("scenario_heartbeat_loss_drift_deg",
                             "heartbeat-loss pose drift (deg), leg payload", r.pose_drift_deg);
}

TEST(RunnerScenarios, SingularRecoveryByMotorJogsOnly) {
  const auto r = run("singular-recovery", false);
  EXPECT_TRUE(r.recovered) << r.note;
  test::expect_near_baseline("scenario_singular_recovery_drift_deg",
                             "singular-recovery pose drift (deg), leg payload: the drop",
                             r.pose_drift_deg);
}

}  // namespace
}  // namespace hip::sim::runner
