// tests/runner/test_reboot.cpp: a drive that reboots and a firmware that is replaced, in lockstep
// with gravity (sim/runner/scenario_reboot.cpp, the rows `drive-reboot` and `master-restart` of
// the fault-reaction policy): the master notices the boot-up and configures the drive again, the
// controller stays in fault with the drive disabled until the user resets and enables; a new
// firmware takes over drives that are running, stopped or in Fault. Each run's pose drift is held
// to its stored baseline (tests/baselines/), so a change in what the joint does shows.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "firmware/canopen/cia402.hpp"
#include "firmware/model/default_parameters.hpp"
#include "sim/runner/fault_scenario.hpp"
#include "sim/runner/paper_run.hpp"
#include "tests/common/baseline.hpp"

namespace hip::sim::runner {
namespace {

bool has(const ScenarioResult& r, const char* fault) {
  return std::find(r.faults.begin(), r.faults.end(), fault) != r.faults.end();
}

void print(const ScenarioResult& r) { std::printf("[scenario] %s\n", scenario_json(r).c_str()); }

LockstepOptions opts(const model::Parameters<double>& p) {
  LockstepOptions o = paper_options(p, p, true);
  o.record_bus = false;
  return o;
}

TEST(RunnerReboot, DriveRebootIsReconfiguredAndSafeUntilReEnabled) {
  const ScenarioResult r = run_drive_reboot(opts(model::default_parameters<double>()));
  print(r);
  EXPECT_TRUE(r.recovered) << r.note;
  EXPECT_NE(r.note.find("still in fault and drive 2 not enabled"), std::string::npos) << r.note;
  EXPECT_TRUE(has(r, "feedback_missing"));
  test::expect_near_baseline(
      "reboot_drive_default_drift_deg",
      "drive-reboot, default parameters: pose drift (deg) from the reboot to the end",
      r.pose_drift_deg);
}

TEST(RunnerReboot, DriveRebootWithTheLegPayload) {
  const ScenarioResult r = run_drive_reboot(opts(model::leg_payload_parameters<double>()));
  print(r);
  EXPECT_TRUE(r.recovered) << r.note;
  test::expect_near_baseline(
      "reboot_drive_leg_drift_deg",
      "drive-reboot, leg payload: pose drift (deg) from the reboot to the end", r.pose_drift_deg);
}

TEST(RunnerReboot, RestartedFirmwareTakesOverTheDrives) {
  const ScenarioResult r = run_master_restart(opts(model::leg_payload_parameters<double>()));
  print(r);
  EXPECT_TRUE(r.recovered) << r.note;
  EXPECT_TRUE(r.faults.empty());
  test::expect_near_baseline(
      "restart_master_leg_drift_deg",
      "master-restart, leg payload: pose drift (deg) from the silence to the end",
      r.pose_drift_deg);
}

// Without a brake (default parameters) only the drives hold the joint while no master runs (6007
// = 3 with 605A = 6): the new firmware keeps them in Quick stop active and enables through 16.
TEST(RunnerReboot, RestartedFirmwareTakesOverTheHeldDrivesDefaultParameters) {
  const ScenarioResult r = run_master_restart(opts(model::default_parameters<double>()));
  print(r);
  EXPECT_TRUE(r.recovered) << r.note;
  EXPECT_TRUE(r.faults.empty());
  EXPECT_NE(r.note.find("quick stop active, quick stop active, quick stop active"),
            std::string::npos)
      << r.note;
  test::expect_near_baseline(
      "restart_master_default_drift_deg",
      "master-restart, default parameters: pose drift (deg) from the silence to the end",
      r.pose_drift_deg);
}

// A drive in Fault when the new firmware starts: the controller reports it, and reset + enable
// bring all three back (the node resets the drive first, controller_node.hpp).
TEST(RunnerReboot, RestartedFirmwareFindsAFaultedDrive) {
  LockstepOptions o = opts(model::default_parameters<double>());
  o.plant.gravity = false;
  LockstepRunner r(o);
  r.bring_up();
  r.run(100);
  r.stall_firmware(300);
  r.drive(2).inject(epos::Fault::kUndervoltage);
  r.run(100);
  r.drive(2).inject(epos::Fault::kUndervoltage, false);
  r.run(200);
  ASSERT_EQ(r.drive(2).state(), canopen::cia402::State::kFault);
  r.restart_firmware();
  r.run_until([&] { return r.node().controller().mode() == control::Mode::kFault; }, 3000,
              "the new firmware reporting the faulted drive");
  const auto& sup = r.node().controller().supervisor();
  bool status_fault = false;
  for (std::size_t i = 0; i < sup.count(); ++i)
    status_fault = status_fault || sup.fault(i).code == control::FaultCode::kDriveStatusFault;
  EXPECT_TRUE(status_fault);
  EXPECT_TRUE(r.node().master().operational());
  ScenarioResult out;
  recover_by_commands(r, out);
  EXPECT_TRUE(out.recovered) << out.note;
}

}  // namespace
}  // namespace hip::sim::runner
