// tests/control/test_controller_faults.cpp: each supervisor fault injected into the Controller in
// lockstep with the stand-in plant: detected within its stated number of cycles (supervisor.hpp),
// the reaction of the policy (fault_codes.hpp) on the drive requests and torques: a hold keeps
// the drives enabled and holding, a quick stop or disable requests it with zero torque; motion
// stays refused until an explicit reset, nothing resets by itself, and the reset returns a hold
// to enabled, the others to ready.
#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "tests/control/rig.hpp"

namespace hip::control {
namespace {

using V = model::Vec3<double>;

struct Injection {
  FaultCode code;
  int max_cycles;  // stated detection latency
  DriveRequest expected_request;
  std::function<void(ControllerInput<double>&)> inject;
  // A hold that cannot be kept escalates to this fault (and its reaction), or none.
  FaultCode escalates_to = FaultCode::kNone;
};

TEST(ControlControllerFaults, EachInjectedFaultReactsAndStaysUntilReset) {
  const auto cfg = default_controller_config(model::default_parameters<double>());
  const auto& sc = cfg.supervisor;
  const Injection cases[] = {
      {FaultCode::kDriveEmcy, 1, DriveRequest::kDisable,
       [](auto& in) { in.axis[0].emcy_code = 0x4210; }},
      {FaultCode::kDriveStatusFault, 1, DriveRequest::kDisable,
       [](auto& in) {
         in.axis[2].drive = DriveStatus::kFault;
         in.axis[2].statusword = 0x0208;
       }},
      {FaultCode::kDriveHeartbeatLost, 1, DriveRequest::kEnable,
       [](auto& in) { in.axis[1].heartbeat_ok = false; }},
      {FaultCode::kFeedbackMissing, sc.tpdo_missing_cycles, DriveRequest::kQuickStop,
       [](auto& in) { in.axis[0].fresh = false; }},
      {FaultCode::kCycleOverrun, sc.overrun_cycles, DriveRequest::kQuickStop,
       [](auto& in) { in.overrun = true; }},
      {FaultCode::kEmergencyStop, 1, DriveRequest::kEnable,
       [](auto& in) { in.emergency_stop = true; }},
      {FaultCode::kDriveLostEnable, 1, DriveRequest::kQuickStop,
       [](auto& in) { in.axis[1].drive = DriveStatus::kQuickStop; }},
      {FaultCode::kCurrentLimit, sc.current_cycles, DriveRequest::kDisable,
       [](auto& in) {
         in.axis[2].current_valid = true;
         in.axis[2].current = 20.0;
       }},
      // Workspace: the encoders report a pose beyond Table 1's extension limit (beta > 45 deg).
      {FaultCode::kWorkspaceLimit, 1, DriveRequest::kEnable,
       [](auto& in) {
         const auto th = model::inverse_kinematics(V(0, 0.83, 0)).theta;
         for (int i = 0; i < 3; ++i) in.axis[static_cast<std::size_t>(i)].theta = th[i];
       },
       // The encoders jumped 0.83 rad in one cycle: the rate estimate's spike latches overspeed,
       // whose quick stop takes over from the hold.
       FaultCode::kOverspeed},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(std::string(fault_name(c.code)));
    test::Rig rig(cfg);
    rig.bring_up();
    ASSERT_EQ(rig.out.mode, Mode::kEnabled);
    rig.inject = c.inject;
    int cycles = 0;
    while (rig.out.mode != Mode::kFault && cycles < 500) {
      rig.step();
      ++cycles;
    }
    ASSERT_EQ(rig.out.mode, Mode::kFault);
    EXPECT_LE(cycles, c.max_cycles);
    bool found = false;
    for (int k = 0; k < rig.out.fault_count; ++k)
      found = found || rig.out.faults[static_cast<std::size_t>(k)].code == c.code;
    EXPECT_TRUE(found) << "first latched: " << fault_name(rig.out.faults[0].code);
    EXPECT_EQ(rig.out.drive[0], c.expected_request);
    const bool hold = fault_reaction(c.code) == FaultReaction::kHold;
    EXPECT_EQ(hold, c.expected_request == DriveRequest::kEnable);
    if (!hold) {
      EXPECT_EQ(rig.out.torque[0], 0.0);
    }
    // The condition goes away: still in fault, for 0.3 s, with the drives as the reaction left
    // them (enabled and holding, or not enabled without torque); a motion command is refused.
    if (c.escalates_to != FaultCode::kNone) {
      rig.run(300);
      ASSERT_EQ(rig.out.mode, Mode::kFault);
      bool escalated = false;
      for (int k = 0; k < rig.out.fault_count; ++k)
        escalated = escalated || rig.out.faults[static_cast<std::size_t>(k)].code == c.escalates_to;
      EXPECT_TRUE(escalated) << "second latched: " << fault_name(rig.out.faults[1].code);
      EXPECT_EQ(rig.out.reaction, fault_reaction(c.escalates_to));
      continue;
    }
    rig.inject = nullptr;
    for (int k = 0; k < 300; ++k) {
      rig.step(k == 100 ? CommandType::kMoveTo : CommandType::kNone, V(0.1, 0, 0));
      ASSERT_EQ(rig.out.mode, Mode::kFault);
      for (std::size_t i = 0; i < 3; ++i) {
        ASSERT_EQ(rig.out.drive[i] == DriveRequest::kEnable, hold);
        if (!hold) {
          ASSERT_EQ(rig.out.torque[i], 0.0);
        }
      }
      if (k == 100) {
        EXPECT_EQ(rig.out.reply.refusal, Refusal::kFaultActive);
      }
    }
    rig.step(CommandType::kReset);
    EXPECT_TRUE(rig.out.reply.accepted);
    EXPECT_EQ(rig.out.mode, hold ? Mode::kEnabled : Mode::kReady);
    EXPECT_EQ(rig.out.fault_count, 0);
  }
}

TEST(ControlControllerFaults, EnableTimeoutWhenDrivesNeverEnable) {
  auto cfg = default_controller_config(model::default_parameters<double>());
  test::Rig rig(cfg);
  rig.inject = [](ControllerInput<double>& in) {
    for (auto& a : in.axis) {
      a.drive = DriveStatus::kDisabled;  // the drives ignore the request...
      a.theta = 0.0;                     // ...and a brake holds the joint at home
    }
  };
  rig.run(3);
  rig.step(CommandType::kEnable);
  int cycles = 0;
  while (rig.out.mode != Mode::kFault && cycles < 2000) {
    rig.step();
    ++cycles;
  }
  EXPECT_EQ(rig.out.faults[0].code, FaultCode::kEnableTimeout);
  EXPECT_NEAR(cycles, cfg.enable_timeout / cfg.period, 2);
  EXPECT_EQ(rig.out.drive[0], DriveRequest::kDisable);
}

TEST(ControlControllerFaults, PlannedMotionThroughForbiddenPoseIsRefused) {
  auto cfg = default_controller_config(model::default_parameters<double>());
  cfg.supervisor.speed_limit = 0.5;  // eq. 36 needs ~1.35 rad/s at the motors
  test::Rig rig(cfg);
  rig.bring_up();
  rig.step(CommandType::kRunPaper);
  int k = 0;
  while (!rig.out.motion_reply.valid && k < 2000) {
    rig.step();
    ++k;
  }
  ASSERT_TRUE(rig.out.motion_reply.valid);
  EXPECT_FALSE(rig.out.motion_reply.accepted);
  EXPECT_EQ(rig.out.motion_reply.refusal, Refusal::kTooFast);
  EXPECT_EQ(rig.out.mode, Mode::kEnabled);  // still holding, nothing moved
}

}  // namespace
}  // namespace hip::control
