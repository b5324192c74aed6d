// tests/epos/test_cia402_device.cpp: every CiA 402 transition (0-16) from the device side, table
// driven, through SDO writes of the controlword exactly as a master would make them; the
// statusword each state reports; option codes 605A/605B/605C and statusword bits 9, 11, 12.
#include "tests/epos/drive_harness.hpp"

namespace hip::sim::epos::test {
namespace {

using State = canopen::cia402::State;
namespace od = canopen::od;

struct TransitionCase {
  const char* name;
  std::vector<std::uint16_t> setup;  // controlwords that reach the source state
  std::vector<std::pair<canopen::ObjectAddress, std::int16_t>> options;
  State source;
  std::uint16_t command;
  State target;
  int transition;
};

class EposCia402Transition : public ::testing::TestWithParam<TransitionCase> {};

TEST_P(EposCia402Transition, FromTheDeviceSide) {
  const TransitionCase& c = GetParam();
  Harness h;
  for (const auto& [addr, v] : c.options) ASSERT_EQ(h.write(addr, v, 2), 0u);
  for (std::uint16_t cw : c.setup) h.controlword(cw);
  ASSERT_EQ(h.drive.state(), c.source) << c.name;
  h.controlword(c.command);
  h.run_ms(5);  // ramps from standstill end at once
  EXPECT_EQ(h.drive.state(), c.target) << c.name;
  EXPECT_EQ(h.drive.last_transition(), c.transition) << c.name;
  EXPECT_EQ(canopen::cia402::decode_state(static_cast<std::uint16_t>(*h.read(od::kStatusword))),
            c.target);
}

const std::vector<std::uint16_t> kToReady{0x06};
const std::vector<std::uint16_t> kToSwitchedOn{0x06, 0x07};
const std::vector<std::uint16_t> kToEnabled{0x06, 0x07, 0x0F};
const std::vector<std::uint16_t> kToQuickStop{0x06, 0x07, 0x0F, 0x02};

INSTANTIATE_TEST_SUITE_P(
    All, EposCia402Transition,
    ::testing::Values(
        TransitionCase{
            "t2 shutdown", {}, {}, State::kSwitchOnDisabled, 0x06, State::kReadyToSwitchOn, 2},
        TransitionCase{
            "t3 switch on", kToReady, {}, State::kReadyToSwitchOn, 0x07, State::kSwitchedOn, 3},
        TransitionCase{"t3+4 enable from ready",
                       kToReady,
                       {},
                       State::kReadyToSwitchOn,
                       0x0F,
                       State::kOperationEnabled,
                       4},
        TransitionCase{"t4 enable operation",
                       kToSwitchedOn,
                       {},
                       State::kSwitchedOn,
                       0x0F,
                       State::kOperationEnabled,
                       4},
        TransitionCase{"t5 disable operation 605C=1 ramp",
                       kToEnabled,
                       {},
                       State::kOperationEnabled,
                       0x07,
                       State::kSwitchedOn,
                       5},
        TransitionCase{"t5 disable operation 605C=0",
                       kToEnabled,
                       {{od::kDisableOperationOption, 0}},
                       State::kOperationEnabled,
                       0x07,
                       State::kSwitchedOn,
                       5},
        TransitionCase{
            "t6 shutdown", kToSwitchedOn, {}, State::kSwitchedOn, 0x06, State::kReadyToSwitchOn, 6},
        TransitionCase{"t7 disable voltage",
                       kToReady,
                       {},
                       State::kReadyToSwitchOn,
                       0x00,
                       State::kSwitchOnDisabled,
                       7},
        TransitionCase{"t7 quick stop",
                       kToReady,
                       {},
                       State::kReadyToSwitchOn,
                       0x02,
                       State::kSwitchOnDisabled,
                       7},
        TransitionCase{"t8 shutdown 605B=0",
                       kToEnabled,
                       {},
                       State::kOperationEnabled,
                       0x06,
                       State::kReadyToSwitchOn,
                       8},
        TransitionCase{"t8 shutdown 605B=1 ramp",
                       kToEnabled,
                       {{od::kShutdownOption, 1}},
                       State::kOperationEnabled,
                       0x06,
                       State::kReadyToSwitchOn,
                       8},
        TransitionCase{"t9 disable voltage",
                       kToEnabled,
                       {},
                       State::kOperationEnabled,
                       0x00,
                       State::kSwitchOnDisabled,
                       9},
        TransitionCase{"t10 disable voltage",
                       kToSwitchedOn,
                       {},
                       State::kSwitchedOn,
                       0x00,
                       State::kSwitchOnDisabled,
                       10},
        TransitionCase{"t10 quick stop",
                       kToSwitchedOn,
                       {},
                       State::kSwitchedOn,
                       0x02,
                       State::kSwitchOnDisabled,
                       10},
        TransitionCase{"t11 quick stop 605A=6 stays",
                       kToEnabled,
                       {},
                       State::kOperationEnabled,
                       0x02,
                       State::kQuickStopActive,
                       11},
        TransitionCase{"t11 then t12 605A=2",
                       kToEnabled,
                       {{od::kQuickStopOption, 2}},
                       State::kOperationEnabled,
                       0x02,
                       State::kSwitchOnDisabled,
                       12},
        TransitionCase{"t11 then t12 605A=0 coast",
                       kToEnabled,
                       {{od::kQuickStopOption, 0}},
                       State::kOperationEnabled,
                       0x02,
                       State::kSwitchOnDisabled,
                       12},
        TransitionCase{"t12 disable voltage",
                       kToQuickStop,
                       {},
                       State::kQuickStopActive,
                       0x00,
                       State::kSwitchOnDisabled,
                       12},
        TransitionCase{"t16 enable op 605A=6",
                       kToQuickStop,
                       {},
                       State::kQuickStopActive,
                       0x0F,
                       State::kOperationEnabled,
                       16},
        TransitionCase{"t16 enable op 605A=5",
                       kToQuickStop,
                       {{od::kQuickStopOption, 5}},
                       State::kQuickStopActive,
                       0x0F,
                       State::kOperationEnabled,
                       16},
        TransitionCase{"no t2 from switch on in SOD",
                       {},
                       {},
                       State::kSwitchOnDisabled,
                       0x07,
                       State::kSwitchOnDisabled,
                       1},
        TransitionCase{"no enable from SOD",
                       {},
                       {},
                       State::kSwitchOnDisabled,
                       0x0F,
                       State::kSwitchOnDisabled,
                       1},
        TransitionCase{"no fault reset effect in ready",
                       kToReady,
                       {},
                       State::kReadyToSwitchOn,
                       0x86,
                       State::kReadyToSwitchOn,
                       2}),
    [](const ::testing::TestParamInfo<TransitionCase>& info) {
      std::string n;
      for (const char* c = info.param.name; *c; ++c)
        n += std::isalnum(static_cast<unsigned char>(*c)) ? *c : '_';
      return n;
    });

TEST(EposCia402, Transitions0And1AtPowerOn) {
  DriveConfig cfg;
  cfg.init_time = 2'000'000;
  FrameQueue out;
  Epos4Drive d(1, out, cfg);
  d.power_on(0);
  EXPECT_EQ(d.state(), State::kNotReadyToSwitchOn);
  EXPECT_EQ(d.last_transition(), 0);
  EXPECT_EQ(d.statusword() & 0x4F, 0x00);
  d.step(1'000'000, 100'000, {});
  EXPECT_EQ(d.state(), State::kNotReadyToSwitchOn);
  d.step(2'000'000, 100'000, {});
  EXPECT_EQ(d.state(), State::kSwitchOnDisabled);
  EXPECT_EQ(d.last_transition(), 1);
}

TEST(EposCia402, Transitions13_14_15ThroughAFault) {
  Harness h;
  h.controlword(0x06);
  h.controlword(0x0F);
  ASSERT_EQ(h.drive.state(), State::kOperationEnabled);
  h.motor.set_state(0.0, 200.0);  // spinning: the quick-stop ramp of 605E = 2 takes time
  h.drive.inject(Fault::kFollowingError);
  h.step();
  EXPECT_EQ(h.drive.state(), State::kFaultReactionActive);
  EXPECT_EQ(h.drive.last_transition(), 13);
  EXPECT_EQ(h.drive.statusword() & 0x4F, 0x0F);
  h.drive.inject(Fault::kFollowingError, false);
  h.run_ms(500);
  EXPECT_EQ(h.drive.state(), State::kFault);
  EXPECT_EQ(h.drive.last_transition(), 14);
  EXPECT_EQ(h.drive.statusword() & 0x4F, 0x08);
  h.controlword(0x80);
  EXPECT_EQ(h.drive.state(), State::kSwitchOnDisabled);
  EXPECT_EQ(h.drive.last_transition(), 15);
}

TEST(EposCia402, FaultResetNeedsARisingEdgeAndAClearedCause) {
  Harness h;
  h.drive.inject(Fault::kEncoderLoss);
  h.step(2);
  ASSERT_EQ(h.drive.state(), State::kFault);
  h.controlword(0x80);  // cause still present
  EXPECT_EQ(h.drive.state(), State::kFault);
  h.drive.inject(Fault::kEncoderLoss, false);
  h.controlword(0x80);  // no new edge
  EXPECT_EQ(h.drive.state(), State::kFault);
  h.controlword(0x00);
  h.controlword(0x80);
  EXPECT_EQ(h.drive.state(), State::kSwitchOnDisabled);
}

TEST(EposCia402, StatuswordValuesPerState) {
  Harness h;
  EXPECT_EQ(h.drive.statusword(), 0x0040);
  h.controlword(0x06);
  EXPECT_EQ(h.drive.statusword(), 0x0021);
  h.controlword(0x07);
  EXPECT_EQ(h.drive.statusword(), 0x0023);
  h.controlword(0x0F);
  // Voltage enabled; mode 1 (PP) at rest without a set-point: target reached (bit 10), no
  // set-point acknowledge (bit 12).
  EXPECT_EQ(h.drive.statusword(), 0x0437);
  h.controlword(0x02);
  h.run_ms(2);
  EXPECT_EQ(h.drive.statusword(), 0x0417);  // quick stop active, at rest (bit 10)
}

TEST(EposCia402, Bit9RemoteIsNmtOperational) {
  Harness h;
  EXPECT_FALSE(h.drive.statusword() & canopen::cia402::sw::kRemote);
  h.nmt(canopen::NmtCommand::kStart);
  h.step();
  EXPECT_TRUE(h.drive.statusword() & canopen::cia402::sw::kRemote);
  h.nmt(canopen::NmtCommand::kEnterPreOperational);
  h.step();
  EXPECT_FALSE(h.drive.statusword() & canopen::cia402::sw::kRemote);
}

TEST(EposCia402, Bit12FollowsCommandAndBit11InternalLimitInCst) {
  Harness h;
  ASSERT_EQ(h.write(od::kModesOfOperation, 10, 1), 0u);
  h.controlword(0x06);
  h.controlword(0x0F);
  EXPECT_TRUE(h.drive.statusword() & canopen::cia402::sw::kFollowsCommand);
  EXPECT_FALSE(h.drive.statusword() & canopen::cia402::sw::kInternalLimit);
  ASSERT_EQ(h.write(od::kOutputCurrentLimit, 1000, 4),
            static_cast<std::uint32_t>(SdoAbort::kDeviceState));  // not while enabled
  ASSERT_EQ(h.write(od::kTargetTorque, 1000, 2), 0u);  // 1000 per mille of 5 A: 5 A > 15 A? no
  h.step();
  EXPECT_FALSE(h.drive.statusword() & canopen::cia402::sw::kInternalLimit);
  ASSERT_EQ(h.write(od::kTargetTorque, 3500, 2), 0u);  // 17.5 A > 15 A limit
  h.step();
  EXPECT_TRUE(h.drive.statusword() & canopen::cia402::sw::kInternalLimit);
  h.controlword(0x02);
  EXPECT_FALSE(h.drive.statusword() & canopen::cia402::sw::kFollowsCommand);
}

TEST(EposCia402, QuickStopRampsAtQuickStopDeceleration) {
  Harness h;
  ASSERT_EQ(h.write(od::kModesOfOperation, 9, 1), 0u);
  h.controlword(0x06);
  h.controlword(0x0F);
  ASSERT_EQ(h.write(od::kTargetVelocity, 3000, 4), 0u);
  h.run_ms(300);
  ASSERT_NEAR(h.motor.velocity_rad_s() * 60 / 6.283185307, 3000, 30);
  ASSERT_EQ(h.write(od::kQuickStopDeceleration, 20000, 4), 0u);  // rpm/s: 3000 rpm -> 150 ms
  h.controlword(0x02);
  h.run_ms(75);
  EXPECT_NEAR(h.motor.velocity_rad_s() * 60 / 6.283185307, 1500, 150);
  EXPECT_EQ(h.drive.state(), State::kQuickStopActive);
  h.run_ms(100);
  EXPECT_NEAR(h.motor.velocity_rad_s(), 0.0, 1.0);
  EXPECT_TRUE(h.drive.statusword() & canopen::cia402::sw::kTargetReached);
  EXPECT_TRUE(h.drive.last_command().power_stage_enabled);  // 605A = 6: held in quick stop
}

}  // namespace
}  // namespace hip::sim::epos::test
