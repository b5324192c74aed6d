// tests/epos/test_profile_modes.cpp: profile position (6060 = 1) and profile velocity (3) on the
// simple motor, through SDO as a master would drive them: absolute and relative moves reach the
// target with the profile's velocity (6081) and acceleration / deceleration (6083 / 6084) and set
// target reached (bit 10); the set-point handshake (bits 4/12), the one-deep buffer and "change
// set immediately" (bit 5); halt (bit 8); PV reaching 60FF within 606D; mode switches while
// moving; and 6060 accepting exactly the modes 6502 advertises.
#include <algorithm>
#include <cmath>
#include <vector>

#include "tests/epos/drive_harness.hpp"

namespace hip::sim::epos::test {
namespace {

namespace od = canopen::od;
namespace sw = canopen::cia402::sw;
using State = canopen::cia402::State;
constexpr double kRadSToRpm = 60.0 / 6.283185307179586;
constexpr std::uint32_t kAbortRange = static_cast<std::uint32_t>(SdoAbort::kRange);

// Encoder 500 pulses (2000 counts/turn, the default): 1 rpm = 33.3 counts/s.
void configure(Harness& h, std::int64_t velocity_rpm, std::int64_t accel_rpm_s,
               std::int64_t decel_rpm_s) {
  ASSERT_EQ(h.write(od::kProfileVelocity, velocity_rpm, 4), 0u);
  ASSERT_EQ(h.write(od::kProfileAcceleration, accel_rpm_s, 4), 0u);
  ASSERT_EQ(h.write(od::kProfileDeceleration, decel_rpm_s, 4), 0u);
}

void enable(Harness& h, std::int8_t mode) {
  ASSERT_EQ(h.write(od::kModesOfOperation, mode, 1), 0u);
  h.controlword(0x06);
  h.controlword(0x0F);
  ASSERT_EQ(h.drive.state(), State::kOperationEnabled);
  ASSERT_EQ(h.read(od::kModesOfOperationDisplay), static_cast<std::uint32_t>(mode));
}

bool bit(Harness& h, std::uint16_t mask) { return h.drive.statusword() & mask; }

// Gives a set-point (607A, then bit 4 with the other bits), checks the acknowledge and drops bit 4.
void set_point(Harness& h, std::int32_t target, std::uint16_t bits = 0) {
  ASSERT_EQ(h.write(od::kTargetPosition, target, 4), 0u);
  ASSERT_FALSE(bit(h, sw::kSetPointAcknowledge));
  h.controlword(static_cast<std::uint16_t>(0x1F | bits));
  ASSERT_TRUE(bit(h, sw::kSetPointAcknowledge));
  h.controlword(static_cast<std::uint16_t>(0x0F | bits));
}

struct Motion {
  double peak_rpm = 0.0;          // the motor
  double peak_accel_rpm_s = 0.0;  // the motor, over 10 ms windows
  double peak_decel_rpm_s = 0.0;
  double demand_peak_rpm = 0.0;          // the profile (6062), over 20 ms windows
  double demand_peak_accel_rpm_s = 0.0;  // over 40 ms windows of those
  double demand_peak_decel_rpm_s = 0.0;
  double reached_after_s = -1.0;  // bit 10 first set
  double max_position = -1e300, min_position = 1e300;
  std::int64_t max_following_error = 0;  // |60F4|
};

// Runs up to `seconds`, sampling every 1 ms, until bit 10 has been set for 50 ms. The demand's
// speeds come from 6062 differences: 1 count of rounding is 1.5 rpm over 20 ms and 75 rpm/s
// over 40 ms, at 2000 counts per turn.
Motion watch(Harness& h, double seconds) {
  Motion m;
  std::vector<double> demand{static_cast<double>(h.drive.od().get(od::kPositionDemand))};
  double v_window_start = h.motor.velocity_rad_s() * kRadSToRpm;
  for (int ms = 1; ms <= static_cast<int>(seconds * 1000); ++ms) {
    h.run_ms(1);
    demand.push_back(static_cast<double>(h.drive.od().get(od::kPositionDemand)));
    const double v = h.motor.velocity_rad_s() * kRadSToRpm;
    m.peak_rpm = std::max(m.peak_rpm, std::abs(v));
    const auto p = static_cast<double>(h.drive.position_counts());
    m.max_position = std::max(m.max_position, p);
    m.min_position = std::min(m.min_position, p);
    m.max_following_error = std::max<std::int64_t>(
        m.max_following_error, std::llabs(h.drive.od().get(od::kFollowingErrorActual)));
    if (ms % 10 == 0) {
      const double a = (std::abs(v) - std::abs(v_window_start)) / 0.01;
      m.peak_accel_rpm_s = std::max(m.peak_accel_rpm_s, a);
      m.peak_decel_rpm_s = std::max(m.peak_decel_rpm_s, -a);
      v_window_start = v;
    }
    if (bit(h, sw::kTargetReached) && m.reached_after_s < 0) m.reached_after_s = ms * 1e-3;
    if (m.reached_after_s >= 0 && ms * 1e-3 > m.reached_after_s + 0.05) break;
  }
  std::vector<double> rpm;  // at 20 ms windows, every 1 ms
  for (std::size_t i = 20; i < demand.size(); ++i)
    rpm.push_back((demand[i] - demand[i - 20]) / 0.02 * 60 / 2000);
  for (std::size_t i = 0; i < rpm.size(); ++i) {
    m.demand_peak_rpm = std::max(m.demand_peak_rpm, std::abs(rpm[i]));
    if (i >= 40) {
      const double a = (std::abs(rpm[i]) - std::abs(rpm[i - 40])) / 0.04;
      m.demand_peak_accel_rpm_s = std::max(m.demand_peak_accel_rpm_s, a);
      m.demand_peak_decel_rpm_s = std::max(m.demand_peak_decel_rpm_s, -a);
    }
  }
  return m;
}

TEST(EposPp, AbsoluteAndRelativeMovesKeepTheProfileAndReachTheTarget) {
  Harness h;
  configure(h, 1500, 5000, 3000);
  ASSERT_EQ(h.write(od::kPositionWindow, 10, 4), 0u);     // counts
  ASSERT_EQ(h.write(od::kPositionWindowTime, 5, 2), 0u);  // ms
  enable(h, 1);
  // No set-point yet: held where enabled, target reached.
  h.run_ms(20);
  EXPECT_TRUE(bit(h, sw::kTargetReached));
  EXPECT_EQ(h.drive.position_counts(), 0);

  // Absolute 30000 counts (15 turns): 0.3 s up to 1500 rpm, 0.2 s cruise, 0.5 s down = 1.0 s.
  set_point(h, 30000);
  EXPECT_FALSE(bit(h, sw::kTargetReached));
  const Motion a = watch(h, 2.0);
  EXPECT_NEAR(a.demand_peak_rpm, 1500.0, 2.0);
  EXPECT_NEAR(a.demand_peak_accel_rpm_s, 5000.0, 80.0);
  EXPECT_NEAR(a.demand_peak_decel_rpm_s, 3000.0, 80.0);
  // The motor follows through the loops' lag: measured 1505 rpm, 5291 / 3191 rpm/s over 10 ms.
  EXPECT_NEAR(a.peak_rpm, 1505.0, 3.0);
  EXPECT_NEAR(a.peak_accel_rpm_s, 5291.0, 50.0);
  EXPECT_NEAR(a.peak_decel_rpm_s, 3191.0, 30.0);
  EXPECT_NEAR(a.reached_after_s, 1.0 + 0.005, 0.02);  // the trapezoid, then the 6068 window time
  EXPECT_LE(a.max_position, 30000.0 + 10.0);
  EXPECT_NEAR(static_cast<double>(h.drive.position_counts()), 30000.0, 10.0);
  EXPECT_EQ(static_cast<std::int32_t>(*h.read(od::kPositionDemand)), 30000);
  RecordProperty("pp_peak_rpm", std::to_string(a.peak_rpm));
  RecordProperty("pp_reached_after_s", std::to_string(a.reached_after_s));

  // Relative -6000 from the preceding target: 24000. A triangle: peak sqrt(2 s a d / (a + d)).
  set_point(h, -6000, canopen::cia402::cw::kRelative);
  const Motion r = watch(h, 2.0);
  const double a_c = 5000.0 * 2000 / 60, d_c = 3000.0 * 2000 / 60;                // counts/s^2
  const double peak = std::sqrt(2 * 6000 * a_c * d_c / (a_c + d_c)) * 60 / 2000;  // rpm
  EXPECT_NEAR(r.peak_rpm, peak, 0.01 * peak);  // measured 824.8 against 821.6
  EXPECT_GT(r.reached_after_s, 0.0);
  EXPECT_GE(r.min_position, 24000.0 - 10.0);
  EXPECT_NEAR(static_cast<double>(h.drive.position_counts()), 24000.0, 10.0);
  EXPECT_EQ(h.drive.state(), State::kOperationEnabled);
}

TEST(EposPp, BufferedSetPointWaitsAndChangeImmediatelyReplaces) {
  Harness h;
  configure(h, 1000, 10000, 10000);
  enable(h, 1);
  set_point(h, 20000);  // 10 turns at up to 1000 rpm: 0.7 s
  h.run_ms(100);
  // Bit 5 = 0: queued behind the running move; bit 12 stays set while the buffer is full.
  ASSERT_EQ(h.write(od::kTargetPosition, 0, 4), 0u);
  h.controlword(0x1F);
  EXPECT_TRUE(bit(h, sw::kSetPointAcknowledge));
  h.controlword(0x0F);
  EXPECT_TRUE(bit(h, sw::kSetPointAcknowledge));
  const Motion m = watch(h, 3.0);
  EXPECT_GE(m.max_position, 20000.0 - 10.0);  // the first move was completed
  EXPECT_NEAR(static_cast<double>(h.drive.position_counts()), 0.0, 10.0);
  EXPECT_FALSE(bit(h, sw::kSetPointAcknowledge));

  // Bit 5 = 1: the new target replaces the running one mid-move.
  set_point(h, 20000);
  h.run_ms(100);
  set_point(h, 2000, canopen::cia402::cw::kChangeSetImmediately);
  const Motion n = watch(h, 3.0);
  EXPECT_LT(n.max_position, 8000.0);  // turned back long before 20000
  EXPECT_NEAR(static_cast<double>(h.drive.position_counts()), 2000.0, 10.0);
}

TEST(EposPp, HaltStopsAtTheProfileDecelerationAndReleaseContinues) {
  Harness h;
  configure(h, 1200, 6000, 6000);
  enable(h, 1);
  set_point(h, 40000);
  h.run_ms(300);         // cruising at 1200 rpm
  h.controlword(0x10F);  // halt
  const Motion stop = watch(h, 1.0);
  EXPECT_NEAR(stop.demand_peak_decel_rpm_s, 6000.0, 80.0);
  EXPECT_NEAR(stop.peak_decel_rpm_s, 6178.0, 60.0);  // the motor, measured
  EXPECT_NEAR(stop.reached_after_s, 0.2, 0.02);      // 1200 rpm / 6000 rpm/s; bit 10 = halted
  EXPECT_LT(std::abs(h.motor.velocity_rad_s() * kRadSToRpm), 5.0);
  EXPECT_LT(static_cast<double>(h.drive.position_counts()), 40000.0 - 10000.0);
  h.controlword(0x0F);  // release: the move goes on to its target
  EXPECT_FALSE(bit(h, sw::kTargetReached));
  watch(h, 3.0);
  EXPECT_NEAR(static_cast<double>(h.drive.position_counts()), 40000.0, 10.0);
  EXPECT_TRUE(bit(h, sw::kTargetReached));
}

TEST(EposPv, ReachesTheTargetVelocityAlongTheRamp) {
  Harness h;
  configure(h, 1000, 2000, 4000);
  ASSERT_EQ(h.write(od::kTargetVelocity, 1200, 4), 0u);
  ASSERT_EQ(h.write(od::kVelocityWindow, 10, 2), 0u);
  enable(h, 3);
  const Motion up = watch(h, 2.0);  // 1200 rpm at 2000 rpm/s: 0.6 s (6081 is PP's, not PV's)
  EXPECT_NEAR(up.peak_accel_rpm_s, 2040.0,
              20.0);  // the motor (PV has no demand position), measured
  EXPECT_NEAR(up.reached_after_s, 0.6, 0.02);
  EXPECT_NEAR(h.motor.velocity_rad_s() * kRadSToRpm, 1200.0, 10.0);
  EXPECT_NEAR(static_cast<std::int32_t>(*h.read(od::kVelocityActual)), 1200, 10);
  EXPECT_EQ(static_cast<std::int32_t>(*h.read(od::kVelocityDemand)), 1200);

  // Down through zero to -600: 1200 / 4000 (6084) + 600 / 2000 (6083) = 0.6 s.
  ASSERT_EQ(h.write(od::kTargetVelocity, -600, 4), 0u);
  EXPECT_FALSE(bit(h, sw::kTargetReached));
  const Motion down = watch(h, 2.0);
  EXPECT_NEAR(down.peak_decel_rpm_s, 4080.0, 40.0);  // measured
  EXPECT_NEAR(down.reached_after_s, 0.6, 0.02);
  EXPECT_NEAR(h.motor.velocity_rad_s() * kRadSToRpm, -600.0, 10.0);

  // 607F bounds PV.
  ASSERT_EQ(h.write(od::kMaxProfileVelocity, 800, 4), 0u);
  ASSERT_EQ(h.write(od::kTargetVelocity, 3000, 4), 0u);
  h.run_ms(1500);
  EXPECT_NEAR(h.motor.velocity_rad_s() * kRadSToRpm, 800.0, 10.0);
  EXPECT_FALSE(bit(h, sw::kTargetReached));  // 60FF is not reached
}

TEST(EposModes, SwitchWhileMovingStartsFromTheShaftsState) {
  Harness h;
  configure(h, 1000, 5000, 5000);
  ASSERT_EQ(h.write(od::kTargetVelocity, 1000, 4), 0u);
  enable(h, 3);
  h.run_ms(400);
  ASSERT_NEAR(h.motor.velocity_rad_s() * kRadSToRpm, 1000.0, 10.0);
  // PV -> PP while enabled at 1000 rpm: no set-point, so the profile brakes at 6084 from the
  // shaft's speed and returns to where the switch happened; no jolt, no following error.
  const std::int64_t at_switch = h.drive.position_counts();
  ASSERT_EQ(h.write(od::kModesOfOperation, 1, 1), 0u);
  EXPECT_EQ(h.read(od::kModesOfOperationDisplay), 1u);
  h.run_ms(1);  // 6062 was the actual position in PV: measure the demand from PP's first cycles
  const Motion m = watch(h, 1.0);
  EXPECT_NEAR(m.demand_peak_decel_rpm_s, 5000.0, 80.0);
  EXPECT_NEAR(m.peak_decel_rpm_s, 5729.0, 60.0);  // the motor, measured
  EXPECT_LT(m.max_following_error, 20);           // measured 13 counts
  EXPECT_GT(m.reached_after_s, 0.0);
  EXPECT_NEAR(static_cast<double>(h.drive.position_counts() - at_switch), 0.0, 10.0);
  EXPECT_EQ(h.drive.state(), State::kOperationEnabled);
  // PP -> CSP: holds 607A, which the master sets to the actual position first.
  ASSERT_EQ(h.write(od::kTargetPosition, static_cast<std::int32_t>(h.drive.position_counts()), 4),
            0u);
  ASSERT_EQ(h.write(od::kModesOfOperation, 8, 1), 0u);
  EXPECT_EQ(h.read(od::kModesOfOperationDisplay), 8u);
  const std::int64_t held = h.drive.position_counts();
  h.run_ms(200);
  EXPECT_NEAR(static_cast<double>(h.drive.position_counts() - held), 0.0, 3.0);
  EXPECT_TRUE(bit(h, sw::kFollowsCommand));
}

TEST(EposModes, AcceptsExactlyTheModesItAdvertises) {
  Harness h;
  const std::uint32_t supported = *h.read(od::kSupportedDriveModes);
  EXPECT_EQ(supported, 0x3A5u);                         // PP, PV, homing, CSP, CSV, CST
  EXPECT_EQ(h.read(od::kModesOfOperationDisplay), 1u);  // the power-up mode is advertised
  EXPECT_TRUE(supported & 1u);
  for (int m = -128; m <= 127; ++m) {
    // CiA 402: mode m in 1..10 is bit m - 1 (bit 4 reserved); negative modes are the maker's.
    const bool advertised = m >= 1 && m <= 10 && ((supported >> (m - 1)) & 1u);
    const std::uint32_t abort = h.write(od::kModesOfOperation, m, 1);
    EXPECT_EQ(abort, advertised ? 0u : kAbortRange) << "mode " << m;
    if (advertised) {
      h.step();
      EXPECT_EQ(static_cast<std::int8_t>(*h.read(od::kModesOfOperationDisplay)), m);
    }
  }
  // Interpolated position (7) in particular is refused and the mode shown stays.
  ASSERT_EQ(h.write(od::kModesOfOperation, 9, 1), 0u);
  EXPECT_EQ(h.write(od::kModesOfOperation, 7, 1), kAbortRange);
  h.step();
  EXPECT_EQ(h.read(od::kModesOfOperationDisplay), 9u);
  // 6086: linear ramps only.
  EXPECT_EQ(h.write(od::kMotionProfileType, 1, 2), kAbortRange);
  EXPECT_EQ(h.write(od::kMotionProfileType, 0, 2), 0u);
}

}  // namespace
}  // namespace hip::sim::epos::test
