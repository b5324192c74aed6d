// tests/epos/test_faults.cpp: each fault (injected, and from its real cause in the motor
// feedback) sends its EPOS4 EMCY code with the right error register bits, lands in 1003/603F, and
// runs the fault reaction 605E (0 coast, 1 slow-down ramp 6084, 2 quick-stop ramp 6085).
#include <cmath>

#include "tests/epos/drive_harness.hpp"

namespace hip::sim::epos::test {
namespace {

namespace od = canopen::od;
using State = canopen::cia402::State;

struct FaultCase {
  const char* name;
  Fault fault;
  std::function<void(MotorFeedback&)> real_cause;  // null: injection only
  std::uint16_t code;
  std::uint8_t register_bits;
};

// CSV at 2000 rpm, NMT operational.
void spin_up(Harness& h) {
  ASSERT_EQ(h.write(od::kModesOfOperation, 9, 1), 0u);
  h.nmt(canopen::NmtCommand::kStart);
  h.controlword(0x06);
  h.controlword(0x0F);
  ASSERT_EQ(h.write(od::kTargetVelocity, 2000, 4), 0u);
  h.run_ms(200);
  ASSERT_GT(h.motor.velocity_rad_s(), 200.0);
  h.take();
}

class EposFault : public ::testing::TestWithParam<std::tuple<FaultCase, bool>> {};

TEST_P(EposFault, EmcyCodeAndQuickStopReaction) {
  const auto& [c, injected] = GetParam();
  ASSERT_TRUE(injected || c.real_cause);
  Harness h;
  spin_up(h);
  if (injected) {
    h.drive.inject(c.fault);
  } else {
    h.tweak = c.real_cause;
  }
  h.step();
  auto e = h.take_id(0x81);
  ASSERT_EQ(e.size(), 1u) << c.name;
  EXPECT_EQ(e[0].len, 8);
  EXPECT_EQ(e[0].data[0] | (e[0].data[1] << 8), c.code);
  EXPECT_EQ(e[0].data[2], c.register_bits);
  EXPECT_EQ(h.drive.state(), State::kFaultReactionActive);
  EXPECT_EQ(h.read(od::kErrorCode), c.code);
  EXPECT_EQ(h.read(0x1003, 1), c.code);
  // 605E = 2: quick-stop ramp at 6085 = 10000 rpm/s, then fault with the power stage off.
  EXPECT_TRUE(h.drive.last_command().power_stage_enabled);
  h.drive.inject(c.fault, false);
  h.tweak = nullptr;
  h.run_ms(100);
  EXPECT_EQ(h.drive.state(), State::kFaultReactionActive);
  EXPECT_NEAR(h.motor.velocity_rad_s() * 60 / 6.283185307, 1000, 120);
  h.run_ms(200);
  EXPECT_EQ(h.drive.state(), State::kFault);
  EXPECT_FALSE(h.drive.last_command().power_stage_enabled);
  EXPECT_EQ(h.drive.last_command().current_demand_A, 0.0);
  // Fault reset: EMCY 0x0000, register cleared, back to switch on disabled.
  h.take();
  h.controlword(0x80);
  EXPECT_EQ(h.drive.state(), State::kSwitchOnDisabled);
  e = h.take_id(0x81);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].data[0] | (e[0].data[1] << 8) | e[0].data[2], 0);
}

const FaultCase kOvercurrent{"overcurrent", Fault::kOvercurrent,
                             [](MotorFeedback& f) { f.current_A = 30.0; }, 0x2310, 0x03};
const FaultCase kUndervoltage{"undervoltage", Fault::kUndervoltage,
                              [](MotorFeedback& f) { f.supply_voltage_V = 6.0; }, 0x3220, 0x05};
const FaultCase kOvervoltage{"overvoltage", Fault::kOvervoltage,
                             [](MotorFeedback& f) { f.supply_voltage_V = 60.0; }, 0x3210, 0x05};
const FaultCase kEncoderLoss{"encoder_loss", Fault::kEncoderLoss,
                             [](MotorFeedback& f) { f.encoder_ok = false; }, 0x7320, 0x81};
// The real cause of a following error is a load the drive cannot hold: RealFollowingErrorInCsp.
const FaultCase kFollowing{"following_error", Fault::kFollowingError, nullptr, 0x8611, 0x81};

std::string case_name(const ::testing::TestParamInfo<std::tuple<FaultCase, bool>>& info) {
  return std::string(std::get<0>(info.param).name) +
         (std::get<1>(info.param) ? "_injected" : "_real");
}

INSTANTIATE_TEST_SUITE_P(Injected, EposFault,
                         ::testing::Combine(::testing::Values(kOvercurrent, kUndervoltage,
                                                              kOvervoltage, kEncoderLoss,
                                                              kFollowing),
                                            ::testing::Values(true)),
                         case_name);
INSTANTIATE_TEST_SUITE_P(RealCause, EposFault,
                         ::testing::Combine(::testing::Values(kOvercurrent, kUndervoltage,
                                                              kOvervoltage, kEncoderLoss),
                                            ::testing::Values(false)),
                         case_name);

TEST(EposFaultReaction, Option0Coasts) {
  Harness h;
  ASSERT_EQ(h.write(od::kFaultReactionOption, 0, 2), 0u);
  spin_up(h);
  h.drive.inject(Fault::kOvercurrent);
  h.step();
  EXPECT_EQ(h.drive.state(), State::kFault);  // no ramp: the fault reaction ends at once
  EXPECT_FALSE(h.drive.last_command().power_stage_enabled);
  const double v = h.motor.velocity_rad_s();
  h.run_ms(50);
  EXPECT_GT(h.motor.velocity_rad_s(), 0.95 * v);  // coasting on viscous friction only
}

TEST(EposFaultReaction, Option1UsesTheSlowDownRamp) {
  Harness h;
  ASSERT_EQ(h.write(od::kFaultReactionOption, 1, 2), 0u);
  ASSERT_EQ(h.write({0x6084, 0}, 4000, 4), 0u);  // rpm/s: 2000 rpm -> 0.5 s
  spin_up(h);
  h.drive.inject(Fault::kUndervoltage);
  h.step();
  h.drive.inject(Fault::kUndervoltage, false);
  h.run_ms(250);
  EXPECT_EQ(h.drive.state(), State::kFaultReactionActive);
  EXPECT_NEAR(h.motor.velocity_rad_s() * 60 / 6.283185307, 1000, 120);
  h.run_ms(400);
  EXPECT_EQ(h.drive.state(), State::kFault);
}

TEST(EposFaultReaction, RealFollowingErrorInCsp) {
  Harness h;
  ASSERT_EQ(h.write(od::kModesOfOperation, 8, 1), 0u);
  ASSERT_EQ(h.write(od::kFollowingErrorWindow, 500, 4), 0u);
  h.controlword(0x06);
  h.controlword(0x0F);
  h.take();
  h.motor.set_load_torque(0.6);  // beyond 15 A x 30.2 mNm/A = 0.45 N m: the drive cannot hold
  ASSERT_EQ(h.write(od::kTorqueConstant, 30200, 4),
            static_cast<std::uint32_t>(SdoAbort::kDeviceState));
  h.run_ms(40);
  auto e = h.take_id(0x81);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].data[0] | (e[0].data[1] << 8), 0x8611);
  EXPECT_NE(h.drive.state(), State::kOperationEnabled);
  EXPECT_EQ(h.read(od::kErrorCode), 0x8611u);
}

TEST(EposFaultReaction, FaultWhileDisabledGoesStraightToFault) {
  Harness h;
  h.drive.inject(Fault::kEncoderLoss);
  h.step();
  EXPECT_EQ(h.drive.state(), State::kFault);
  EXPECT_EQ(h.drive.last_transition(), 14);
}

}  // namespace
}  // namespace hip::sim::epos::test
