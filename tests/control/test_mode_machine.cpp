// tests/control/test_mode_machine.cpp: mode-level admission of host requests, with the reasons.
#include <gtest/gtest.h>

#include "firmware/control/mode_machine.hpp"

namespace hip::control {
namespace {

TEST(ControlModeMachine, AdmissionTable) {
  struct Row {
    Mode m;
    Request r;
    Refusal want;
  };
  const Row rows[] = {
      {Mode::kBoot, Request::kEnable, Refusal::kNotConfigured},
      {Mode::kConfiguring, Request::kMoveTo, Refusal::kNotConfigured},
      {Mode::kReady, Request::kEnable, Refusal::kNone},
      {Mode::kReady, Request::kMoveTo, Refusal::kNotEnabled},
      {Mode::kReady, Request::kJog, Refusal::kNotEnabled},
      {Mode::kReady, Request::kReset, Refusal::kNotInFault},
      {Mode::kReady, Request::kStop, Refusal::kNotMoving},
      {Mode::kReady, Request::kDisable, Refusal::kNone},
      {Mode::kEnabled, Request::kEnable, Refusal::kAlreadyEnabled},
      {Mode::kEnabled, Request::kMoveTo, Refusal::kNone},
      {Mode::kEnabled, Request::kRunTrajectory, Refusal::kNone},
      {Mode::kEnabled, Request::kJog, Refusal::kNone},
      {Mode::kEnabled, Request::kDisable, Refusal::kNone},
      {Mode::kEnabled, Request::kStop, Refusal::kNotMoving},
      {Mode::kMoving, Request::kMoveTo, Refusal::kBusy},
      {Mode::kMoving, Request::kDisable, Refusal::kBusy},
      {Mode::kMoving, Request::kStop, Refusal::kNone},
      {Mode::kFault, Request::kEnable, Refusal::kFaultActive},
      {Mode::kFault, Request::kMoveTo, Refusal::kFaultActive},
      {Mode::kFault, Request::kReset, Refusal::kNone},
      {Mode::kFault, Request::kDisable, Refusal::kNone},
  };
  for (const auto& row : rows)
    EXPECT_EQ(admit(row.m, row.r), row.want) << mode_name(row.m) << " " << request_name(row.r)
                                             << " got " << refusal_name(admit(row.m, row.r));
  EXPECT_EQ(admit(Mode::kReady, Request::kEnable, true), Refusal::kEnablePending);
}

TEST(ControlModeMachine, EmergencyStopAlwaysAdmitted) {
  for (Mode m :
       {Mode::kBoot, Mode::kConfiguring, Mode::kReady, Mode::kEnabled, Mode::kMoving, Mode::kFault})
    EXPECT_EQ(admit(m, Request::kEmergencyStop), Refusal::kNone) << mode_name(m);
}

TEST(ControlModeMachine, NamesAreStable) {
  EXPECT_EQ(mode_name(Mode::kMoving), "moving");
  EXPECT_EQ(refusal_name(Refusal::kBusy), "busy");
  EXPECT_EQ(static_cast<int>(Refusal::kOutOfWorkspace), 8);
}

}  // namespace
}  // namespace hip::control
