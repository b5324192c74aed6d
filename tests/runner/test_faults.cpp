// tests/runner/test_faults.cpp: each supervisor fault injected end to end in lockstep (the
// emulated drive's fault injection, the virtual bus's drop hook, the host inputs of the node),
// while the platform moves: the fault is detected within the stated number of cycles, the
// reaction of the policy (firmware/control/fault_codes.hpp) shows in the drives' statuswords
// (hold: still Operation enabled; quick stop: Quick stop active; disable: not enabled), and
// nothing moves afterwards (until a reset).
// The plant runs without gravity here so that "no motion" is the drives' doing: with gravity a
// disabled axis of this direct-drive mechanism falls (it has no brake), which is physics, not a
// reaction. Latencies stated (cycles of 1 ms from the injection to the latched fault):
//   drive EMCY 3, heartbeat loss 65 (the master's 50 ms consumer timeout + 10 ms heartbeat
//   period), lost TPDOs 3 (tpdo_missing_cycles), jog keepalive loss 205 (its 0.2 s timeout),
//   workspace 3 (after the true pose leaves the limits), e-stop 2, overrun 4 (overrun_cycles + 1).
// The host inputs go through the real controller node (firmware/app, lockstep_host.hpp): a host
// frame is decoded in the host stage after the control step, so the e-stop reaches the core one
// cycle after it was sent, and an overrun is reported to the core one cycle late (TimingInput);
// hence 2 and overrun_cycles + 1 (they were 1 and 3 with the runner's former direct binding).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>

#include "firmware/canopen/cia301.hpp"
#include "firmware/canopen/cia402.hpp"
#include "firmware/control/default_config.hpp"
#include "firmware/model/default_parameters.hpp"
#include "firmware/model/workspace.hpp"
#include "sim/runner/lockstep_runner.hpp"

namespace hip::sim::runner {
namespace {

using canopen::cia402::State;
using control::FaultCode;

LockstepOptions options() {
  LockstepOptions o;
  o.plant_parameters = model::default_parameters<double>();
  o.plant.gravity = false;
  o.controller = control::default_controller_config<double>(o.plant_parameters);
  return o;
}

// Runs until a fault is latched; returns the cycles it took (or -1 after `max`).
int cycles_to_fault(LockstepRunner& r, int max) {
  for (int k = 1; k <= max; ++k) {
    r.cycle();
    if (r.node().controller().supervisor().count() > 0) return k;
  }
  return -1;
}

bool has_fault(const LockstepRunner& r, FaultCode c) {
  auto& rr = const_cast<LockstepRunner&>(r);
  const auto& s = rr.node().controller().supervisor();
  for (std::size_t i = 0; i < s.count(); ++i)
    if (s.fault(i).code == c) return true;
  return false;
}

State drive_state(LockstepRunner& r, int i) {
  return canopen::cia402::decode_state(r.drive(i).statusword());
}

// After the reaction settled (0.3 s), no driven motion for 0.5 s: every link's mean speed stays
// under 0.1 rad/s (the paper motion runs at up to ~1 rad/s). Not zero: the emulated EPOS4 in
// "quick stop active" holds zero speed with its velocity loop only, so the links creep (a
// position hold would stop them).
void expect_no_motion(LockstepRunner& r) {
  r.run(300);
  const Eigen::Vector3d a = r.plant().theta();
  r.run(500);
  const Eigen::Vector3d b = r.plant().theta();
  const double speed = (b - a).cwiseAbs().maxCoeff() / 0.5;
  std::printf("[fault]   afterwards: largest mean link speed %.4f rad/s\n", speed);
  EXPECT_LT(speed, 0.1) << "moved by " << (b - a).transpose();
}

// Bring-up and a motion in progress (the paper trajectory, 0.5 s into it).
void moving(LockstepRunner& r) {
  r.bring_up();
  r.host().command(control::CommandType::kRunPaper);
  r.run(500);
  ASSERT_EQ(r.node().controller().mode(), control::Mode::kMoving);
}

void report(const char* what, int cycles) {
  std::printf("[fault] %s detected after %d cycles\n", what, cycles);
}

// The disable reaction takes the power off every drive: with the holding brake fitted, the
// brakes stop the coasting links and hold them (without one, the links coast on).
TEST(RunnerFaults, DriveEmcyDisablesAllAndTheBrakesHold) {
  LockstepOptions o = options();
  o.plant_parameters.brake.fitted = true;
  o.controller.parameters.brake.fitted = true;
  LockstepRunner r(o);
  moving(r);
  r.drive(0).inject(epos::Fault::kOvercurrent);
  const int n = cycles_to_fault(r, 20);
  report("drive EMCY (overcurrent, node 1)", n);
  ASSERT_GT(n, 0);
  EXPECT_LE(n, 3);
  EXPECT_TRUE(has_fault(r, FaultCode::kDriveEmcy));
  expect_no_motion(r);
  EXPECT_EQ(drive_state(r, 0), State::kFault);
  EXPECT_EQ(drive_state(r, 1), State::kSwitchOnDisabled);
  EXPECT_EQ(drive_state(r, 2), State::kSwitchOnDisabled);
}

TEST(RunnerFaults, HeartbeatLossHoldsWhileTheTpdosArrive) {
  LockstepRunner r(options());
  moving(r);
  hal::FaultRule drop;
  drop.match = {canopen::cob::kHeartbeat + 2, hal::kStdIdMask, false, true};
  drop.decision.action = hal::FaultAction::kDrop;
  ASSERT_TRUE(r.faults().add(drop));
  const int n = cycles_to_fault(r, 200);
  report("drive heartbeat lost (node 2)", n);
  ASSERT_GT(n, 0);
  EXPECT_LE(n, 65);
  EXPECT_TRUE(has_fault(r, FaultCode::kDriveHeartbeatLost));
  expect_no_motion(r);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(drive_state(r, i), State::kOperationEnabled) << i;  // hold
}

TEST(RunnerFaults, LostTpdosQuickStop) {
  LockstepRunner r(options());
  moving(r);
  hal::FaultRule drop;
  drop.match = {canopen::cob::kTpdo1 + 1, hal::kStdIdMask, false, true};
  drop.decision.action = hal::FaultAction::kDrop;
  drop.count = 5;
  ASSERT_TRUE(r.faults().add(drop));
  const int n = cycles_to_fault(r, 20);
  report("lost TPDOs (node 1)", n);
  ASSERT_GT(n, 0);
  EXPECT_LE(n, 3);
  EXPECT_TRUE(has_fault(r, FaultCode::kFeedbackMissing));
  expect_no_motion(r);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(drive_state(r, i), State::kQuickStopActive) << i;
}

TEST(RunnerFaults, JogKeepaliveLossHoldsWithDrivesEnabled) {
  LockstepRunner r(options());
  r.bring_up();
  r.host().command(control::CommandType::kJog, Eigen::Vector3d::Zero(),
                   control::JogFrame::kPlatform);
  r.host().jog(Eigen::Vector3d(0.2, 0.0, 0.0), true);
  r.run(300);
  ASSERT_EQ(r.node().controller().mode(), control::Mode::kMoving);
  r.host().jog(Eigen::Vector3d(0.2, 0.0, 0.0), false);  // the host's frames stop
  const int n = cycles_to_fault(r, 400);
  report("jog keepalive lost", n);
  ASSERT_GT(n, 0);
  EXPECT_LE(n, 205);
  EXPECT_TRUE(has_fault(r, FaultCode::kHostKeepaliveLost));
  expect_no_motion(r);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(drive_state(r, i), State::kOperationEnabled) << i;  // hold
}

TEST(RunnerFaults, WorkspaceViolationHolds) {
  LockstepOptions o = options();
  const double lim = 0.05;
  o.controller.workspace = {-lim, lim, -lim, lim, -lim, lim};
  LockstepRunner r(o);
  r.bring_up();
  r.override_torque({0.03, 0.0, 0.0});  // pushes the platform out (test access at the edge)
  int outside = -1, latched = -1;
  for (int k = 1; k <= 500 && latched < 0; ++k) {
    r.cycle();
    if (outside < 0 && !model::within_limits(r.plant().q(), o.controller.workspace)) outside = k;
    if (r.node().controller().supervisor().count() > 0) latched = k;
  }
  r.clear_override();
  ASSERT_GT(outside, 0);
  ASSERT_GT(latched, 0);
  report("workspace violation (after the true pose left)", latched - outside);
  EXPECT_LE(latched - outside, 3);
  EXPECT_TRUE(has_fault(r, FaultCode::kWorkspaceLimit));
  expect_no_motion(r);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(drive_state(r, i), State::kOperationEnabled) << i;  // hold
}

TEST(RunnerFaults, EmergencyStopHoldsUntilReset) {
  LockstepRunner r(options());
  moving(r);
  r.host().emergency_stop(true);
  const int n = cycles_to_fault(r, 10);
  report("emergency stop", n);
  ASSERT_GT(n, 0);
  EXPECT_LE(n, 2);
  EXPECT_TRUE(has_fault(r, FaultCode::kEmergencyStop));
  r.host().emergency_stop(false);
  expect_no_motion(r);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(drive_state(r, i), State::kOperationEnabled) << i;  // hold
  // A motion request is refused until the reset.
  r.host().command(control::CommandType::kRunPaper);
  r.run(5);
  EXPECT_FALSE(r.host().last_reply().accepted);
  EXPECT_EQ(r.node().controller().mode(), control::Mode::kFault);
}

TEST(RunnerFaults, OverrunQuickStops) {
  LockstepRunner r(options());
  moving(r);
  r.host().report_overrun(true);
  const int n = cycles_to_fault(r, 10);
  report("cycle overrun", n);
  ASSERT_GT(n, 0);
  EXPECT_LE(n, 4);
  EXPECT_TRUE(has_fault(r, FaultCode::kCycleOverrun));
  r.host().report_overrun(false);
  expect_no_motion(r);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(drive_state(r, i), State::kQuickStopActive) << i;
}

}  // namespace
}  // namespace hip::sim::runner
