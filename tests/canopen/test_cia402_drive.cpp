// tests/canopen/test_cia402_drive.cpp: the CiA 402 power state machine from the master's side.
// Table-driven: for every (state, goal) the controlword and the transition number (2-12, 16 as
// per docs/epos4-facts.md section 4; 15 through fault_reset); then the sequences: enable with
// timeouts, the rising edge of the fault reset, quick stop, disable, and errors that name
// state/statusword/EMCY.
#include <gtest/gtest.h>

#include <vector>

#include "firmware/canopen/cia402_drive.hpp"

namespace hip::canopen {
namespace {

using cia402::State;
namespace cw = cia402::cw;
using G = DriveGoal;

struct Row {
  State from;
  DriveGoal goal;
  std::uint16_t controlword;
  int transition;
};

// Every CiA 402 state x every goal.
const std::vector<Row> kTable = {
    {State::kNotReadyToSwitchOn, G::kOperationEnabled, cw::kDisableVoltage, 0},  // 1 is automatic
    {State::kNotReadyToSwitchOn, G::kSwitchOnDisabled, cw::kDisableVoltage, 0},
    {State::kSwitchOnDisabled, G::kSwitchOnDisabled, cw::kDisableVoltage, 0},
    {State::kSwitchOnDisabled, G::kReadyToSwitchOn, cw::kShutdown, 2},
    {State::kSwitchOnDisabled, G::kSwitchedOn, cw::kShutdown, 2},
    {State::kSwitchOnDisabled, G::kOperationEnabled, cw::kShutdown, 2},
    {State::kSwitchOnDisabled, G::kQuickStop, cw::kQuickStopCmd, 0},
    {State::kReadyToSwitchOn, G::kSwitchOnDisabled, cw::kDisableVoltage, 7},
    {State::kReadyToSwitchOn, G::kReadyToSwitchOn, cw::kShutdown, 0},
    {State::kReadyToSwitchOn, G::kSwitchedOn, cw::kSwitchOnCmd, 3},
    {State::kReadyToSwitchOn, G::kOperationEnabled, cw::kSwitchOnCmd, 3},
    {State::kReadyToSwitchOn, G::kQuickStop, cw::kQuickStopCmd, 7},
    {State::kSwitchedOn, G::kSwitchOnDisabled, cw::kDisableVoltage, 10},
    {State::kSwitchedOn, G::kReadyToSwitchOn, cw::kShutdown, 6},
    {State::kSwitchedOn, G::kSwitchedOn, cw::kSwitchOnCmd, 0},
    {State::kSwitchedOn, G::kOperationEnabled, cw::kEnableOperationCmd, 4},
    {State::kSwitchedOn, G::kQuickStop, cw::kQuickStopCmd, 10},
    {State::kOperationEnabled, G::kSwitchOnDisabled, cw::kDisableVoltage, 9},
    {State::kOperationEnabled, G::kReadyToSwitchOn, cw::kShutdown, 8},
    {State::kOperationEnabled, G::kSwitchedOn, cw::kDisableOperation, 5},
    {State::kOperationEnabled, G::kOperationEnabled, cw::kEnableOperationCmd, 0},
    {State::kOperationEnabled, G::kQuickStop, cw::kQuickStopCmd, 11},
    {State::kQuickStopActive, G::kSwitchOnDisabled, cw::kDisableVoltage, 12},
    {State::kQuickStopActive, G::kOperationEnabled, cw::kEnableOperationCmd, 16},
    {State::kQuickStopActive, G::kReadyToSwitchOn, cw::kDisableVoltage, 12},
    {State::kQuickStopActive, G::kQuickStop, cw::kQuickStopCmd, 0},
    {State::kFaultReactionActive, G::kOperationEnabled, cw::kDisableVoltage, 0},  // 14 automatic
    {State::kFault, G::kOperationEnabled, cw::kDisableVoltage, 0},  // 15 only by fault_reset
    {State::kUnknown, G::kOperationEnabled, cw::kDisableVoltage, 0},
};

TEST(CanopenCia402Drive, TransitionTable) {
  for (const Row& r : kTable) {
    const TransitionStep s = next_step(r.from, r.goal);
    EXPECT_EQ(s.controlword, r.controlword)
        << cia402::state_name(r.from) << " -> " << drive_goal_name(r.goal);
    EXPECT_EQ(s.transition, r.transition)
        << cia402::state_name(r.from) << " -> " << drive_goal_name(r.goal);
    // Transitions 0 are exactly the rows where nothing is commanded or the goal holds.
    if (goal_reached(r.from, r.goal)) {
      EXPECT_EQ(s.transition, 0);
    }
  }
}

// A statusword for each state (plus bits 4, 5, 9 as a drive in operational reports them).
std::uint16_t sw(State s) {
  std::uint16_t w = cia402::state_bits(s) | cia402::sw::kRemote;
  if (s == State::kOperationEnabled || s == State::kSwitchedOn || s == State::kReadyToSwitchOn)
    w |= cia402::sw::kQuickStop | cia402::sw::kVoltageEnabled;
  return w;
}

constexpr hal::Nanos kMs = 1'000'000;

TEST(CanopenCia402Drive, EnableSequenceShutdownSwitchOnEnable) {
  Cia402Drive d(100 * kMs);
  d.on_statusword(sw(State::kSwitchOnDisabled), 0);
  d.enable(0);
  std::vector<std::uint16_t> words;
  State s = State::kSwitchOnDisabled;
  for (hal::Nanos t = 0; t < 10 * kMs && !d.at_goal(); t += kMs) {
    const std::uint16_t c = d.update(t);
    words.push_back(c);
    // An ideal drive: one transition per controlword.
    if (s == State::kSwitchOnDisabled && c == cw::kShutdown)
      s = State::kReadyToSwitchOn;
    else if (s == State::kReadyToSwitchOn && c == cw::kSwitchOnCmd)
      s = State::kSwitchedOn;
    else if (s == State::kSwitchedOn && c == cw::kEnableOperationCmd)
      s = State::kOperationEnabled;
    d.on_statusword(sw(s), t);
  }
  EXPECT_TRUE(d.operation_enabled());
  EXPECT_FALSE(d.has_error());
  EXPECT_EQ(words, (std::vector<std::uint16_t>{0x0006, 0x0007, 0x000F}));
  EXPECT_EQ(d.update(20 * kMs), 0x000F);  // holds
}

TEST(CanopenCia402Drive, StepTimeoutNamesStateStatuswordAndEmcy) {
  Cia402Drive d(100 * kMs);
  d.on_statusword(sw(State::kSwitchOnDisabled), 0);
  d.on_emcy(0x3220);
  d.enable(0);
  d.update(0);  // Shutdown sent, drive never reacts
  d.update(100 * kMs);
  EXPECT_FALSE(d.has_error());
  d.update(100 * kMs + 1);
  ASSERT_TRUE(d.has_error());
  const DriveErrorInfo& e = d.error();
  EXPECT_EQ(e.code, DriveError::kTransitionTimeout);
  EXPECT_EQ(e.state, State::kSwitchOnDisabled);
  EXPECT_EQ(e.statusword, sw(State::kSwitchOnDisabled));
  EXPECT_EQ(e.last_emcy, 0x3220);
  EXPECT_EQ(e.goal, DriveGoal::kOperationEnabled);
  EXPECT_EQ(e.name(), "state transition timed out");
  EXPECT_EQ(e.state_name(), "switch on disabled");
}

TEST(CanopenCia402Drive, EachStepHasItsOwnTimeout) {
  Cia402Drive d(100 * kMs);
  d.on_statusword(sw(State::kSwitchOnDisabled), 0);
  d.enable(0);
  d.update(0);
  d.on_statusword(sw(State::kReadyToSwitchOn), 90 * kMs);  // step 1 took 90 ms
  d.update(90 * kMs);
  d.on_statusword(sw(State::kSwitchedOn), 180 * kMs);  // step 2 took 90 ms
  d.update(180 * kMs);
  d.update(270 * kMs);
  EXPECT_FALSE(d.has_error());
  d.on_statusword(sw(State::kOperationEnabled), 275 * kMs);
  EXPECT_TRUE(d.at_goal());
}

TEST(CanopenCia402Drive, FaultResetIsARisingEdgeOfBit7) {
  Cia402Drive d(100 * kMs);
  d.on_statusword(sw(State::kOperationEnabled), 0);
  d.enable(0);
  d.on_emcy(0x2310);
  d.on_statusword(sw(State::kFault), kMs);
  ASSERT_TRUE(d.has_error());
  EXPECT_EQ(d.error().code, DriveError::kFault);
  EXPECT_EQ(d.error().last_emcy, 0x2310);
  EXPECT_EQ(d.update(2 * kMs), 0x0000);  // in fault: bit 7 low, nothing else
  d.fault_reset(3 * kMs);
  EXPECT_FALSE(d.has_error());
  EXPECT_EQ(d.update(3 * kMs), 0x0000);  // low first ...
  EXPECT_EQ(d.update(4 * kMs), 0x0080);  // ... then the rising edge
  EXPECT_EQ(d.update(5 * kMs), 0x0080);  // held until the drive leaves Fault
  d.on_statusword(sw(State::kSwitchOnDisabled), 6 * kMs);
  EXPECT_EQ(d.update(6 * kMs), 0x0000);  // bit 7 dropped; goal is now Switch on disabled
  EXPECT_EQ(d.goal(), DriveGoal::kSwitchOnDisabled);
  EXPECT_FALSE(d.has_error());
}

TEST(CanopenCia402Drive, FaultResetTimeout) {
  Cia402Drive d(100 * kMs);
  d.on_statusword(sw(State::kFault), 0);
  d.fault_reset(0);
  d.update(0);
  for (hal::Nanos t = kMs; t <= 100 * kMs; t += kMs) EXPECT_EQ(d.update(t), 0x0080);
  EXPECT_EQ(d.update(101 * kMs), 0x0000);
  EXPECT_EQ(d.error().code, DriveError::kFaultResetTimeout);
  EXPECT_EQ(d.error().state, State::kFault);
}

TEST(CanopenCia402Drive, QuickStopAndDisable) {
  Cia402Drive d;
  d.on_statusword(sw(State::kOperationEnabled), 0);
  d.enable(0);
  d.quick_stop(kMs);
  EXPECT_EQ(d.update(kMs), cw::kQuickStopCmd);  // 11
  d.on_statusword(sw(State::kQuickStopActive), 2 * kMs);
  EXPECT_TRUE(d.at_goal());
  EXPECT_FALSE(d.has_error());
  d.disable(3 * kMs);
  EXPECT_EQ(d.update(3 * kMs), cw::kDisableVoltage);  // 12
  d.on_statusword(sw(State::kSwitchOnDisabled), 4 * kMs);
  EXPECT_EQ(d.update(4 * kMs), cw::kShutdown);  // 2
  d.on_statusword(sw(State::kReadyToSwitchOn), 5 * kMs);
  EXPECT_TRUE(d.at_goal());
  d.enable(6 * kMs);
  EXPECT_EQ(d.update(6 * kMs), cw::kSwitchOnCmd);
}

TEST(CanopenCia402Drive, UnexpectedStopIsAnErrorAndIsNotUndoneByItself) {
  Cia402Drive d;
  d.on_statusword(sw(State::kOperationEnabled), 0);
  d.enable(0);
  d.update(0);
  d.on_emcy(0x8130);
  d.on_statusword(sw(State::kQuickStopActive), kMs);  // the drive stopped on its own (6007)
  ASSERT_TRUE(d.has_error());
  EXPECT_EQ(d.error().code, DriveError::kUnexpectedDisable);
  EXPECT_EQ(d.error().state, State::kQuickStopActive);
  EXPECT_EQ(d.error().last_emcy, 0x8130);
  EXPECT_EQ(d.update(2 * kMs), cw::kQuickStopCmd);  // holds the stop, no re-enable
  d.on_statusword(sw(State::kSwitchOnDisabled), 3 * kMs);
  EXPECT_EQ(d.update(4 * kMs), cw::kQuickStopCmd);
  EXPECT_TRUE(d.at_goal());
}

TEST(CanopenCia402Drive, NoStatuswordAndUnknownState) {
  Cia402Drive d(10 * kMs);
  d.enable(0);
  d.update(0);
  d.update(11 * kMs);
  EXPECT_EQ(d.error().code, DriveError::kNoStatusword);
  Cia402Drive u(10 * kMs);
  u.on_statusword(0x0001, 0);  // ready bit alone: no CiA 402 state
  u.update(kMs);
  EXPECT_EQ(u.error().code, DriveError::kUnknownState);
  EXPECT_EQ(u.error().statusword, 0x0001);
}

TEST(CanopenCia402Drive, HeartbeatLossIsNamed) {
  Cia402Drive d;
  d.on_statusword(sw(State::kOperationEnabled), 0);
  d.on_heartbeat_lost(5);
  EXPECT_EQ(d.error().code, DriveError::kHeartbeatLost);
  EXPECT_EQ(d.error().state, State::kOperationEnabled);
  EXPECT_EQ(d.error().time, 5);
}

}  // namespace
}  // namespace hip::canopen
