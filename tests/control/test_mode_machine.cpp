// tests/control/test_mode_machine.cpp: mode-level admission of host requests, with the reasons.
#include <gtest/gtest.h>

#include "firmware/control/mode_machine.hpp"

namespace hip::control {
namespace {

TEST(ControlModeMachine, AdmissionTable) {
  struct Row {
    Mode m;
    CommandType r;
    Refusal want;
  };
  const Row rows[] = {
      {Mode::kBoot, CommandType::kEnable, Refusal::kNotConfigured},
      {Mode::kConfiguring, CommandType::kMoveTo, Refusal::kNotConfigured},
      {Mode::kReady, CommandType::kEnable, Refusal::kNone},
      {Mode::kReady, CommandType::kMoveTo, Refusal::kNotEnabled},
      {Mode::kReady, CommandType::kJog, Refusal::kNotEnabled},
      {Mode::kReady, CommandType::kReset, Refusal::kNotInFault},
      {Mode::kReady, CommandType::kStop, Refusal::kNotMoving},
      {Mode::kReady, CommandType::kDisable, Refusal::kNone},
      {Mode::kEnabled, CommandType::kEnable, Refusal::kAlreadyEnabled},
      {Mode::kEnabled, CommandType::kMoveTo, Refusal::kNone},
      {Mode::kEnabled, CommandType::kRunPaper, Refusal::kNone},
      {Mode::kEnabled, CommandType::kJog, Refusal::kNone},
      {Mode::kEnabled, CommandType::kDisable, Refusal::kNone},
      {Mode::kEnabled, CommandType::kStop, Refusal::kNotMoving},
      {Mode::kMoving, CommandType::kMoveTo, Refusal::kBusy},
      {Mode::kMoving, CommandType::kDisable, Refusal::kBusy},
      {Mode::kMoving, CommandType::kStop, Refusal::kNone},
      {Mode::kFault, CommandType::kEnable, Refusal::kFaultActive},
      {Mode::kFault, CommandType::kMoveTo, Refusal::kFaultActive},
      {Mode::kFault, CommandType::kReset, Refusal::kNone},
      {Mode::kFault, CommandType::kDisable, Refusal::kNone},
  };
  for (const auto& row : rows)
    EXPECT_EQ(admit(row.m, row.r), row.want) << mode_name(row.m) << " " << command_name(row.r)
                                             << " got " << refusal_name(admit(row.m, row.r));
  EXPECT_EQ(admit(Mode::kReady, CommandType::kEnable, true), Refusal::kEnablePending);
}

TEST(ControlModeMachine, EmergencyStopAlwaysAdmitted) {
  for (Mode m :
       {Mode::kBoot, Mode::kConfiguring, Mode::kReady, Mode::kEnabled, Mode::kMoving, Mode::kFault})
    EXPECT_EQ(admit(m, CommandType::kEmergencyStop), Refusal::kNone) << mode_name(m);
}

// The paper trajectory and the table are admitted alike; what starts a motion is said once.
TEST(ControlModeMachine, TrajectoriesAdmittedAlikeAndMotionsNamed) {
  for (Mode m : {Mode::kBoot, Mode::kConfiguring, Mode::kReady, Mode::kEnabled, Mode::kMoving,
                 Mode::kFault, Mode::kHomingRequired, Mode::kHoming})
    EXPECT_EQ(admit(m, CommandType::kRunPaper), admit(m, CommandType::kRunTable)) << mode_name(m);
  int motions = 0;
  for (int c = 0; c <= static_cast<int>(CommandType::kHome); ++c)
    motions += starts_motion(static_cast<CommandType>(c));
  EXPECT_EQ(motions, 4);  // move, paper, table, jog
  EXPECT_TRUE(starts_motion(CommandType::kJog));
  EXPECT_FALSE(starts_motion(CommandType::kStop));
  EXPECT_EQ(admit(Mode::kEnabled, CommandType::kNone), Refusal::kInvalidArgument);
}

TEST(ControlModeMachine, NamesAreStable) {
  EXPECT_EQ(mode_name(Mode::kMoving), "moving");
  EXPECT_EQ(refusal_name(Refusal::kBusy), "busy");
  EXPECT_EQ(static_cast<int>(Refusal::kOutOfWorkspace), 8);
}

}  // namespace
}  // namespace hip::control
