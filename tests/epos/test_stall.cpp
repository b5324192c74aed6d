// tests/epos/test_stall.cpp: a stall of the process running the emulator must not become motion.
// A drive and its motor stepped the way epos-sim steps them (catch_up.hpp: 100 us steps on the
// real-time grid, at most 20 ms caught up per wake-up) take a CSP step of 4000 counts; a 200 ms
// gap in the wake-ups, at the start of the move (largest velocity error) or in its middle (at
// speed), leaves the step as it is without the gap: no overshoot beyond the undisturbed run's, no
// following-error fault. The stall is counted (the catch-up's drop, the drive's own count of the
// gap and of the loop cycles it did not run). A late wake-up within the bound is caught up whole.
#include <algorithm>

#include "sim/epos/catch_up.hpp"
#include "tests/epos/drive_harness.hpp"

namespace hip::sim::epos::test {
namespace {

namespace od = canopen::od;
using State = canopen::cia402::State;
constexpr hal::Nanos kMaxRun = kMaxCatchUp;  // epos-sim's bound

struct StepRun {
  double max_position = 0.0;
  double final_position = 0.0;
  State state = State::kUnknown;
  StallStats catch_up{};
  std::uint64_t drive_stalls = 0;
  hal::Nanos drive_stalled = 0;
  std::uint64_t dropped_cycles = 0;
};

// CSP, 60C2 = 0 (607A taken at once); 607A = 4000 counts by SDO (6065 wider than the step, so
// the step itself is no following error); wake-ups every 100 us, one `gap` later at `gap_at_ms`.
StepRun step_response(hal::Nanos gap, double gap_at_ms) {
  Harness h;
  EXPECT_EQ(h.write(od::kFollowingErrorWindow, 5000, 4), 0u);
  EXPECT_EQ(h.write(od::kModesOfOperation, 8, 1), 0u);
  h.controlword(0x06);
  h.controlword(0x0F);
  EXPECT_EQ(h.drive.state(), State::kOperationEnabled);
  EXPECT_EQ(h.write(od::kTargetPosition, 4000, 4), 0u);
  StepRun r;
  CatchUp clock(h.now, Harness::kDt, kMaxRun);
  const hal::Nanos move_start = h.now;
  hal::Nanos wall = h.now;
  bool gap_taken = false;
  while (wall < move_start + 500'000'000) {
    wall += Harness::kDt;
    if (!gap_taken && wall >= move_start + static_cast<hal::Nanos>(gap_at_ms * 1e6)) {
      wall += gap;
      gap_taken = true;
    }
    clock.drop_stall(wall);
    clock.run(wall, [&](hal::Nanos t, hal::Nanos dt) {
      EXPECT_EQ(dt, Harness::kDt);
      h.motor.set_counts_per_turn(h.drive.encoder_counts_per_turn());  // as epos-sim steps
      const MotorCommand cmd = h.drive.step(t, dt, h.motor.feedback());
      h.motor.advance(cmd, static_cast<double>(dt) * 1e-9);
      r.max_position = std::max(r.max_position, static_cast<double>(h.drive.position_counts()));
    });
  }
  r.final_position = static_cast<double>(h.drive.position_counts());
  r.state = h.drive.state();
  r.catch_up = clock.stats();
  r.drive_stalls = h.drive.stalls();
  r.drive_stalled = h.drive.stalled_time();
  r.dropped_cycles = h.drive.dropped_loop_cycles();
  return r;
}

class EposStall : public ::testing::TestWithParam<double> {};

TEST_P(EposStall, A200msGapDoesNotBecomeMotion) {
  const double gap_at_ms = GetParam();
  const StepRun calm = step_response(0, gap_at_ms);
  const StepRun stalled = step_response(200'000'000, gap_at_ms);
  EXPECT_EQ(calm.catch_up.stalls, 0u);
  EXPECT_EQ(calm.drive_stalls, 0u);
  EXPECT_EQ(calm.dropped_cycles, 0u);
  // The wake-up after the gap is 200.1 ms after the last step: 20 ms of it run, 180.1 ms dropped;
  // the drive sees a 180.1 ms gap (451 loop cycles, the last one partly).
  EXPECT_EQ(stalled.catch_up.stalls, 1u);
  EXPECT_EQ(stalled.catch_up.dropped, 180'100'000);
  EXPECT_EQ(stalled.catch_up.longest, 180'100'000);
  EXPECT_EQ(stalled.drive_stalls, 1u);
  EXPECT_EQ(stalled.drive_stalled, 180'100'000);
  EXPECT_EQ(stalled.dropped_cycles, 451u);
  EXPECT_EQ(stalled.state, State::kOperationEnabled);
  EXPECT_EQ(calm.state, State::kOperationEnabled);
  // The undisturbed step does not overshoot (measured: 4000 counts at most); the stall adds none.
  EXPECT_LE(calm.max_position, 4000.0 + 2.0);
  EXPECT_LE(stalled.max_position, calm.max_position + 2.0);
  EXPECT_NEAR(stalled.final_position, 4000.0, 2.0);
  EXPECT_NEAR(calm.final_position, 4000.0, 2.0);
  RecordProperty("calm_max_counts", std::to_string(calm.max_position));
  RecordProperty("stalled_max_counts", std::to_string(stalled.max_position));
}

// At 1 ms the velocity error is at its largest; at 15 ms the shaft is at speed.
INSTANTIATE_TEST_SUITE_P(GapAt, EposStall, ::testing::Values(1.0, 15.0));

TEST(EposCatchUp, ALateWakeUpWithinTheBoundIsRunWhole) {
  CatchUp clock(0, 100'000, kMaxRun);
  int steps = 0;
  clock.run(100'000, [&](hal::Nanos, hal::Nanos) { ++steps; });
  EXPECT_EQ(steps, 1);
  // Late by the bound and half a step: the grid point is exactly the bound on, all of it is run.
  EXPECT_EQ(clock.drop_stall(100'000 + kMaxRun + 50'000), 0);
  clock.run(100'000 + kMaxRun + 50'000, [&](hal::Nanos, hal::Nanos) { ++steps; });
  EXPECT_EQ(steps, 1 + kMaxRun / 100'000);
  EXPECT_EQ(clock.sim_now(), 100'000 + kMaxRun);
  EXPECT_EQ(clock.stats().stalls, 0u);
  EXPECT_EQ(clock.drop_stall(clock.sim_now() + kMaxRun + 100'000),
            100'000);  // one step more: dropped
  EXPECT_EQ(clock.stats().stalls, 1u);
}

}  // namespace
}  // namespace hip::sim::epos::test
