// tests/epos/test_modes.cpp: CST torque -> current demand (per mille of 6076 through the torque
// constant, output current limit 3001:02), CSV and CSP cascades converging on the simple motor,
// the 2.5 kHz loop rate, and CSP over synchronous RPDOs with 60C2 interpolation.
#include <cmath>

#include "tests/epos/drive_harness.hpp"

namespace hip::sim::epos::test {
namespace {

namespace od = canopen::od;
using State = canopen::cia402::State;
constexpr double kRpm = 6.283185307179586 / 60.0;

void enable(Harness& h, std::int8_t mode) {
  ASSERT_EQ(h.write(od::kModesOfOperation, mode, 1), 0u);
  h.controlword(0x06);
  h.controlword(0x0F);
  ASSERT_EQ(h.drive.state(), State::kOperationEnabled);
}

struct CstCase {
  std::int64_t torque_constant_uNm_A;  // 3001:05
  std::int64_t limit_mA;               // 3001:02
  std::int16_t target_per_mille;       // 6071
  std::int16_t offset_per_mille;       // 60B2
  double expected_A;
  bool limited;
};

class EposCst : public ::testing::TestWithParam<CstCase> {};

TEST_P(EposCst, TorqueTargetToCurrentDemand) {
  const CstCase& c = GetParam();
  Harness h;
  ASSERT_EQ(h.write(od::kTorqueConstant, c.torque_constant_uNm_A, 4), 0u);
  ASSERT_EQ(h.write(od::kOutputCurrentLimit, c.limit_mA, 4), 0u);
  h.motor.set_load_torque(0.0);
  enable(h, 10);
  ASSERT_EQ(h.write(od::kTargetTorque, c.target_per_mille, 2), 0u);
  ASSERT_EQ(h.write(od::kTorqueOffset, c.offset_per_mille, 2), 0u);
  h.step();
  EXPECT_NEAR(h.drive.last_command().current_demand_A, c.expected_A, 1e-9);
  EXPECT_TRUE(h.drive.last_command().power_stage_enabled);
  EXPECT_EQ(bool(h.drive.statusword() & canopen::cia402::sw::kInternalLimit), c.limited);
  // 6077 reports the carried current in per mille of the rated torque.
  h.step();
  const auto actual = static_cast<std::int16_t>(*h.read(od::kTorqueActual));
  EXPECT_NEAR(actual, c.expected_A / 5.0 * 1000.0, 1.0);
}

INSTANTIATE_TEST_SUITE_P(
    Table, EposCst,
    ::testing::Values(
        // 6076 = 5000 mA x 30.2 mNm/A = 151 mNm; 500 per mille = 75.5 mNm = 2.5 A.
        CstCase{30200, 15000, 500, 0, 2.5, false}, CstCase{30200, 15000, -500, 0, -2.5, false},
        CstCase{30200, 15000, 400, 100, 2.5, false},
        CstCase{30200, 2000, 500, 0, 2.0, true},  // clamped at 3001:02
        CstCase{30200, 2000, -900, 0, -2.0, true},
        CstCase{0, 15000, 1000, 0, 5.0, false},       // no torque constant: per mille of 3001:01
        CstCase{30200, 15000, 3000, 0, 15.0, false},  // exactly at the limit
        CstCase{30200, 15000, 3200, 0, 15.0, true}));

TEST(EposCsv, ConvergesAndReportsVelocityActual) {
  Harness h;
  enable(h, 9);
  ASSERT_EQ(h.write(od::kTargetVelocity, 1500, 4), 0u);
  h.run_ms(150);
  EXPECT_NEAR(h.motor.velocity_rad_s(), 1500 * kRpm, 0.01 * 1500 * kRpm);
  h.run_ms(100);
  EXPECT_NEAR(static_cast<std::int32_t>(*h.read(od::kVelocityActual)), 1500, 3);
  EXPECT_TRUE(h.drive.statusword() & canopen::cia402::sw::kFollowsCommand);
  // Max motor speed 6080 limits the reference and raises bit 11.
  h.controlword(0x07);
  h.run_ms(300);
  ASSERT_EQ(h.write(od::kMaxMotorSpeed, 1000, 4), 0u);
  h.controlword(0x0F);
  h.run_ms(200);
  EXPECT_NEAR(h.motor.velocity_rad_s(), 1000 * kRpm, 0.02 * 1000 * kRpm);
  EXPECT_TRUE(h.drive.statusword() & canopen::cia402::sw::kInternalLimit);
}

TEST(EposCsv, VelocityLoopRunsAt2500Hz) {
  Harness h;
  enable(h, 9);
  ASSERT_EQ(h.write(od::kTargetVelocity, 10, 4), 0u);  // small: the current stays unsaturated
  int changes = 0;
  double last = h.drive.last_command().current_demand_A;
  for (int i = 0; i < 40; ++i) {  // 4 ms at 100 us steps
    h.step();
    const double d = h.drive.last_command().current_demand_A;
    if (d != last) ++changes;
    last = d;
  }
  EXPECT_EQ(changes, 10);  // one loop update per 400 us
}

TEST(EposCsp, HoldsAndTracksOverSynchronousRpdos) {
  Harness h;
  // RPDO1 {6040, 607A} synchronous; 60C2 = 1 ms; encoder 1024 pulses (4096 counts/turn).
  ASSERT_EQ(h.write(0x1600, 0, 0, 1), 0u);
  ASSERT_EQ(h.write(0x1600, 1, canopen::pdo_map_entry(od::kControlword, 16), 4), 0u);
  ASSERT_EQ(h.write(0x1600, 2, canopen::pdo_map_entry(od::kTargetPosition, 32), 4), 0u);
  ASSERT_EQ(h.write(0x1600, 0, 2, 1), 0u);
  ASSERT_EQ(h.write(0x1400, 2, 1, 1), 0u);
  ASSERT_EQ(h.write(od::kInterpolationPeriodValue, 1, 1), 0u);
  ASSERT_EQ(h.write(od::kEncoderPulses, 1024, 4), 0u);
  ASSERT_EQ(h.write(od::kModesOfOperation, 8, 1), 0u);
  h.nmt(canopen::NmtCommand::kStart);
  const auto rpdo = [&](std::uint16_t cw, std::int32_t target) {
    const auto t = static_cast<std::uint32_t>(target);
    h.send(0x201, {static_cast<std::uint8_t>(cw), static_cast<std::uint8_t>(cw >> 8),
                   static_cast<std::uint8_t>(t), static_cast<std::uint8_t>(t >> 8),
                   static_cast<std::uint8_t>(t >> 16), static_cast<std::uint8_t>(t >> 24)});
  };
  // Enable over PDOs with the target at the actual position, one cycle per ms.
  for (std::uint16_t cw : {0x06, 0x0F, 0x0F}) {
    rpdo(cw, 0);
    h.sync();
    h.run_ms(1);
  }
  ASSERT_EQ(h.drive.state(), State::kOperationEnabled);
  // Two turns (8192 counts) in 0.5 s along a minimum-jerk profile (peak 450 rpm).
  double max_error = 0.0;
  for (int k = 0; k <= 500; ++k) {
    const double s = k / 500.0;
    const auto target = static_cast<std::int32_t>(
        std::lround(8192.0 * (10 * s * s * s - 15 * s * s * s * s + 6 * s * s * s * s * s)));
    rpdo(0x0F, target);
    h.sync();
    h.run_ms(1);
    max_error = std::max(
        max_error, std::abs(static_cast<double>(h.drive.od().get(od::kFollowingErrorActual))));
  }
  h.run_ms(200);
  h.sync();
  EXPECT_EQ(h.drive.state(), State::kOperationEnabled);
  EXPECT_LT(max_error, 10.0);  // counts (measured: 2), against a window of 2000
  EXPECT_NEAR(h.drive.od().get(od::kPositionActual), 8192, 2);
  EXPECT_NEAR(h.motor.angle_rad(), 2 * 6.283185307179586, 2 * 6.283185307179586 / 4096);
  RecordProperty("csp_max_following_error_counts", std::to_string(max_error));
}

TEST(EposCsp, EncoderCounterWrapsWithoutAJump) {
  Harness h;
  h.motor.set_state(2147483000.0 * 6.283185307179586 / 2000.0, 0.0);  // near INT32_MAX counts
  h.step();
  const std::int32_t counts = h.motor.feedback().encoder_counts;
  ASSERT_EQ(h.write(od::kTargetPosition, counts, 4), 0u);  // the master sets 607A = 6064 first
  enable(h, 8);
  const std::int64_t before = h.drive.position_counts();
  ASSERT_EQ(h.write(od::kTargetPosition,
                    static_cast<std::int32_t>(
                        static_cast<std::uint32_t>(h.motor.feedback().encoder_counts) + 1000u),
                    4),
            0u);
  h.run_ms(300);
  EXPECT_NEAR(static_cast<double>(h.drive.position_counts() - before), 1000.0, 3.0);
  EXPECT_LT(h.drive.od().get(od::kPositionActual), 0);  // the 32-bit counter wrapped
  EXPECT_EQ(h.drive.state(), State::kOperationEnabled);
}

}  // namespace
}  // namespace hip::sim::epos::test
