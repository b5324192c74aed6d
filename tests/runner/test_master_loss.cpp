// tests/runner/test_master_loss.cpp: the master lost mid-motion, in lockstep with gravity, default
// parameters and the leg payload (sim/runner/scenario_master_loss.hpp): killed, the drives'
// abort-connection reaction (6007 = 3 with 605A = 6) brings the joint to rest within 2 deg of the
// pose at the silence and holds it there on the drives' own loops, powered, for seconds (the
// excursion on the way there too); a new firmware takes the held drives over and the enable
// (transition 16) does not drop it. A 45 ms stall does not drop it either. Each figure is held to
// its stored baseline (tests/baselines/).
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "firmware/model/default_parameters.hpp"
#include "sim/runner/fault_scenario.hpp"
#include "sim/runner/paper_run.hpp"
#include "sim/runner/scenario_master_loss.hpp"
#include "tests/common/baseline.hpp"

namespace hip::sim::runner {
namespace {

// The joint must come to rest within this of where it was when the master went silent.
constexpr double kRestLimitDeg = 2.0;

LockstepOptions opts(const model::Parameters<double>& p) {
  LockstepOptions o = paper_options(p, p, true);
  o.record_bus = false;
  o.record_telemetry = false;
  return o;
}

void print(const MasterLossResult& r) {
  std::printf("[master-loss] %s speed %.3f deg/s rest %.6g deg wander %.6g deg takeover %.6g deg\n",
              scenario_json(r.scenario).c_str(), r.speed_at_silence_deg_s, r.rest_offset_deg,
              r.hold_wander_deg, r.takeover_drift_deg);
}

// The peak excursion, too, is held to the limit: the drives' hold is tuned on the load
// (sim/runner/load_tuned_gains.hpp), so it does not swing past the rest pose.
void check_kill(const MasterLossResult& r, const std::string& tag, const std::string& what) {
  print(r);
  EXPECT_TRUE(r.held_in_quick_stop) << r.scenario.note;
  EXPECT_TRUE(r.scenario.recovered) << r.scenario.note;
  EXPECT_TRUE(r.scenario.faults.empty()) << r.scenario.note;
  EXPECT_LT(r.rest_offset_deg, kRestLimitDeg) << r.scenario.note;
  EXPECT_LT(r.scenario.pose_drift_deg, kRestLimitDeg) << r.scenario.note;
  test::expect_near_baseline(
      "master_kill_" + tag + "_peak_deg",
      "master-kill, " + what + ": largest excursion from the pose at the silence, whole run (deg)",
      r.scenario.pose_drift_deg);
  test::expect_near_baseline(
      "master_kill_" + tag + "_rest_deg",
      "master-kill, " + what + ": rest pose against the pose at the silence (deg)",
      r.rest_offset_deg);
  // Nothing moves over the last 2 s of the silence: with the leg payload its brake ([brake]
  // fitted) engages outside Operation enabled and locks the shaft; on the default rig the drives'
  // velocity loop has settled, its integral carrying the gravity load.
  EXPECT_LT(r.hold_wander_deg, 1e-6) << r.scenario.note;
  test::expect_near_baseline(
      "master_kill_" + tag + "_takeover_deg",
      "master-kill, " + what + ": largest excursion from the restart to the end (deg)",
      r.takeover_drift_deg, 3.0);
}

TEST(RunnerMasterLoss, KilledMidMoveDefaultParameters) {
  check_kill(run_master_kill(opts(model::default_parameters<double>())), "default",
             "default parameters");
}

TEST(RunnerMasterLoss, KilledMidMoveLegPayload) {
  check_kill(run_master_kill(opts(model::leg_payload_parameters<double>())), "leg", "leg payload");
}

// The stall outlasts the drives' consumer time (1016): they hold by themselves, the returning
// controller latches drive_lost_enable (quick stop: they keep holding), reset and enable bring
// them back through 16. Nothing switches their power off (communication EMCYs are not drive
// faults, drive_binding.hpp).
void check_stall(const MasterLossResult& r, const std::string& tag, const std::string& what) {
  print(r);
  EXPECT_TRUE(r.held_in_quick_stop) << r.scenario.note;
  EXPECT_TRUE(r.scenario.recovered) << r.scenario.note;
  ASSERT_EQ(r.scenario.faults.size(), 1u) << r.scenario.note;
  EXPECT_EQ(r.scenario.faults[0], "drive_lost_enable");
  EXPECT_LT(r.scenario.pose_drift_deg, kRestLimitDeg) << r.scenario.note;
  test::expect_near_baseline(
      "master_stall_" + tag + "_drift_deg",
      "master-stall 45 ms, " + what + ": largest excursion from the stall's start (deg)",
      r.scenario.pose_drift_deg);
}

TEST(RunnerMasterLoss, StalledMidMoveDefaultParameters) {
  check_stall(run_master_stall(opts(model::default_parameters<double>())), "default",
              "default parameters");
}

TEST(RunnerMasterLoss, StalledMidMoveLegPayload) {
  check_stall(run_master_stall(opts(model::leg_payload_parameters<double>())), "leg",
              "leg payload");
}

}  // namespace
}  // namespace hip::sim::runner
