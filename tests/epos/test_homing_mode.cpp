// tests/epos/test_homing_mode.cpp: homing mode (6060 = 6) on the simple motor, driven by SDO as
// a master would: each method -1..-4 (current threshold on a mechanical stop, with and without
// index), 33/34 (index) and 37 (actual position) finds its reference and re-zeros the counter so
// that reference + 607C reads 30B1; the statusword bits 10/12/13 through start, run, interrupt
// (controlword bit 4 low) and error (an index search that meets no index); 6098 refuses methods
// the emulator does not run.
#include <cmath>
#include <cstdint>

#include "tests/epos/drive_harness.hpp"

namespace hip::sim::epos::test {
namespace {

namespace od = canopen::od;
namespace sw = canopen::cia402::sw;
using State = canopen::cia402::State;
constexpr double kTwoPi = 6.283185307179586;
constexpr std::uint32_t kAbortRange = static_cast<std::uint32_t>(SdoAbort::kRange);
constexpr std::uint16_t kHomingBits = sw::kTargetReached | sw::kHomingAttained | sw::kHomingError;

// A shaft between two stiff, damped stops (the load torque of the simple motor), with the
// encoder's index at angle 0.3 rad: counts_per_turn 2000, so the index latches count 95.
struct StopRig {
  static constexpr double kUpper = 1.0, kLower = -1.0;  // rad
  static constexpr double kStiffness = 50.0;            // N m/rad
  static constexpr double kDamping = 0.05;              // N m s/rad
  static constexpr double kIndex = 0.3;

  explicit StopRig(double start = 0.0, bool stops = true) : h(1) {
    SimpleMotorParams p;
    p.index_angle = kIndex;
    h.motor = SimpleMotor(p);
    h.motor.set_state(start, 0.0);
    if (stops) {
      h.tweak = [this](MotorFeedback&) {
        const double a = h.motor.angle_rad(), w = h.motor.velocity_rad_s();
        double load = 0.0;
        if (a > kUpper) load = kStiffness * (a - kUpper) + kDamping * w;
        if (a < kLower) load = kStiffness * (a - kLower) + kDamping * w;
        h.motor.set_load_torque(load);
      };
    }
    h.step();
  }
  std::int64_t counts(double angle) const {
    return static_cast<std::int64_t>(std::floor(angle * 2000 / kTwoPi));
  }

  void configure(int method, std::int64_t offset = 0, std::int64_t home = 0) {
    ASSERT_EQ(h.write(od::kHomingMethod, method, 1), 0u);
    ASSERT_EQ(h.write(od::kHomingSwitchSpeed, 60, 4), 0u);  // rpm: 1 turn/s
    ASSERT_EQ(h.write(od::kHomingZeroSpeed, 10, 4), 0u);
    ASSERT_EQ(h.write(od::kHomingAcceleration, 600, 4), 0u);
    ASSERT_EQ(h.write(od::kHomingCurrentThreshold, 500, 2), 0u);  // mA
    ASSERT_EQ(h.write(od::kHomeOffset, offset, 4), 0u);
    ASSERT_EQ(h.write(od::kHomePosition, home, 4), 0u);
    ASSERT_EQ(h.write(od::kModesOfOperation, 6, 1), 0u);
    h.controlword(0x06);
    h.controlword(0x0F);
    ASSERT_EQ(h.drive.state(), State::kOperationEnabled);
    ASSERT_EQ(h.read(od::kModesOfOperationDisplay), 6u);
  }
  // Starts (bit 4) and runs until attained or error, at most `limit_s`; returns the seconds taken.
  double home(double limit_s = 10.0) {
    h.controlword(0x1F);
    double t = 0.0;
    while (t < limit_s && !(h.drive.statusword() & (sw::kHomingAttained | sw::kHomingError))) {
      h.run_ms(1);
      t += 1e-3;
    }
    return t;
  }
  std::uint16_t bits() const { return h.drive.statusword() & kHomingBits; }
  // The counter's value where the shaft's angle is `angle`, after homing.
  std::int64_t drive_counts_at(double angle) const {
    return h.drive.position_counts() - counts(h.motor.angle_rad()) + counts(angle);
  }

  Harness h;
};

TEST(EposHoming, CurrentThresholdPositiveWithIndexFindsTheFirstIndexBelowTheStop) {
  StopRig r(-0.5);
  r.configure(-1, 0, 1000);
  EXPECT_EQ(r.bits(), sw::kTargetReached);  // not started: "interrupted or not started"
  r.h.controlword(0x1F);
  r.h.run_ms(50);
  EXPECT_EQ(r.bits(), 0u);  // in progress
  const double t = r.home();
  ASSERT_EQ(r.bits(), sw::kTargetReached | sw::kHomingAttained);
  EXPECT_LT(t, 5.0);
  // The index at 0.3 rad reads 30B1 exactly; the shaft rests there (607C = 0).
  EXPECT_EQ(r.drive_counts_at(StopRig::kIndex), 1000);
  EXPECT_NEAR(r.h.motor.angle_rad(), StopRig::kIndex, 3 * kTwoPi / 2000);
  // 6064 follows the shifted counter.
  r.h.sync();
  EXPECT_EQ(static_cast<std::int32_t>(*r.h.read(od::kPositionActual)),
            static_cast<std::int32_t>(r.h.drive.position_counts()));
}

TEST(EposHoming, CurrentThresholdNegativeWithIndexAndOffset) {
  StopRig r(0.6);
  r.configure(-2, 200, -50);
  r.home();
  ASSERT_EQ(r.bits(), sw::kTargetReached | sw::kHomingAttained);
  // Moving up from the lower stop, the first index is at 0.3 - 2 pi? No: -1 .. 1 holds only the one
  // at 0.3 rad. The reference reads 30B1 - 607C; the shaft rests 200 counts above it.
  EXPECT_EQ(r.drive_counts_at(StopRig::kIndex), -50 - 200);
  EXPECT_NEAR(static_cast<double>(r.h.drive.position_counts()), -50.0, 3.0);
}

TEST(EposHoming, CurrentThresholdWithoutIndexTakesTheStop) {
  for (int method : {-3, -4}) {
    StopRig r(0.0);
    r.configure(method, 0, 0);
    r.home();
    ASSERT_EQ(r.bits(), sw::kTargetReached | sw::kHomingAttained) << method;
    const double stop = method == -3 ? StopRig::kUpper : StopRig::kLower;
    // The stop's angle reads 0 within the contact's give under the threshold current (a count).
    EXPECT_NEAR(static_cast<double>(r.drive_counts_at(stop)), 0.0, 1.0) << method;
  }
}

TEST(EposHoming, IndexMethodsFindTheIndexInTheirDirection) {
  {
    StopRig r(0.8);  // 33: negative, down to 0.3
    r.configure(33, 0, 7);
    r.home();
    ASSERT_EQ(r.bits(), sw::kTargetReached | sw::kHomingAttained);
    EXPECT_EQ(r.drive_counts_at(StopRig::kIndex), 7);
  }
  {
    StopRig r(-0.5);  // 34: positive, up to 0.3
    r.configure(34, 0, -7);
    r.home();
    ASSERT_EQ(r.bits(), sw::kTargetReached | sw::kHomingAttained);
    EXPECT_EQ(r.drive_counts_at(StopRig::kIndex), -7);
  }
}

TEST(EposHoming, ActualPositionSetsTheCounterWithoutMoving) {
  StopRig r(0.2);
  r.configure(37, 0, 12345);
  const double before = r.h.motor.angle_rad();
  const double t = r.home();
  ASSERT_EQ(r.bits(), sw::kTargetReached | sw::kHomingAttained);
  EXPECT_LT(t, 0.01);
  EXPECT_NEAR(r.h.motor.angle_rad(), before, 1e-3);
  EXPECT_NEAR(static_cast<double>(r.h.drive.position_counts()), 12345.0, 1.0);
}

TEST(EposHoming, IndexSearchWithoutIndexEndsInHomingError) {
  SimpleMotorParams p;
  p.index_angle = 0.3;
  StopRig r(0.0, false);
  // No index within one turn: the shaft would have to pass it; a turn of travel with the pulse
  // suppressed is what a missing index channel looks like.
  r.h.tweak = [](MotorFeedback& fb) { fb.index_pulses = 0; };
  r.configure(34, 0, 0);
  r.home(15.0);
  EXPECT_EQ(r.bits(), sw::kTargetReached | sw::kHomingError);
  // The drive holds where the error was found.
  const double at = r.h.motor.angle_rad();
  r.h.run_ms(200);
  EXPECT_NEAR(r.h.motor.angle_rad(), at, 0.05);
}

TEST(EposHoming, BitFourLowInterruptsAndHolds) {
  StopRig r(-0.5);
  r.configure(-1);
  r.h.controlword(0x1F);
  r.h.run_ms(200);
  EXPECT_EQ(r.bits(), 0u);
  r.h.controlword(0x0F);
  EXPECT_EQ(r.bits(), sw::kTargetReached);  // interrupted
  r.h.run_ms(300);
  const double at = r.h.motor.angle_rad();
  r.h.run_ms(300);
  EXPECT_NEAR(r.h.motor.angle_rad(), at, 0.01);
  EXPECT_LT(at, StopRig::kUpper);
  // A new rising edge starts again from here and completes.
  r.home();
  EXPECT_EQ(r.bits(), sw::kTargetReached | sw::kHomingAttained);
}

TEST(EposHoming, MethodsItDoesNotRunAreRefused) {
  Harness h;
  for (int m : {-5, 0, 1, 2, 7, 17, 35, 38})
    EXPECT_EQ(h.write(od::kHomingMethod, m, 1), kAbortRange) << m;
  for (int m : {-4, -3, -2, -1, 33, 34, 37}) EXPECT_EQ(h.write(od::kHomingMethod, m, 1), 0u) << m;
}

}  // namespace
}  // namespace hip::sim::epos::test
