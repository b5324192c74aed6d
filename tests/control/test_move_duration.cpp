// tests/control/test_move_duration.cpp: a move that takes exactly the duration the host asks
// for (minimum-jerk quintic, trajectory_quintic.hpp plan_move_in) or is refused with
// duration_too_short when the velocity/acceleration limits do not allow it; and the row-by-row
// table upload (Controller::table_begin/push/finish/abort) with its range checks.
#include <gtest/gtest.h>

#include <cmath>

#include "tests/control/rig.hpp"

namespace hip::control {
namespace {

using test::Rig;
using V = model::Vec3<double>;

ControllerConfig<double> config() {
  return default_controller_config(model::default_parameters<double>());
}

TEST(ControlMoveDuration, TimedQuinticTakesExactlyTheDurationAndEndsAtRest) {
  const MotionLimits<double> lim{};
  TrajectorySample<double> from;
  from.q = V(0.0, 0.1, -0.05);
  const V target(0.2, -0.1, 0.1);
  QuinticSegment<double> seg;
  ASSERT_EQ(plan_move_in(from, target, 1.7, lim, seg).status, PlanStatus::kOk);
  EXPECT_DOUBLE_EQ(seg.duration(), 1.7);
  const auto end = seg.sample(1.7);
  EXPECT_NEAR((end.q - target).norm(), 0.0, 1e-12);
  EXPECT_NEAR(end.qdot.norm(), 0.0, 1e-12);
  EXPECT_NEAR(end.qddot.norm(), 0.0, 1e-9);
  // The rest-to-rest minimum-jerk profile peaks at 1.875 d / T in the middle.
  EXPECT_NEAR(seg.sample(0.85).qdot[0], 1.875 * 0.2 / 1.7, 1e-9);
}

TEST(ControlMoveDuration, TooShortForTheLimitsIsRefusedAndTheShortestPlanIsAccepted) {
  const MotionLimits<double> lim{};  // 1.5 rad/s, 6 rad/s^2, 0.2 s
  TrajectorySample<double> from;
  const V target(0.5, 0.0, 0.0);
  QuinticSegment<double> seg;
  // 0.5 rad in 0.3 s needs 1.875 * 0.5 / 0.3 = 3.1 rad/s: over the 1.5 rad/s limit.
  EXPECT_EQ(plan_move_in(from, target, 0.3, lim, seg).status, PlanStatus::kTooShort);
  EXPECT_EQ(plan_move_in(from, V(0.001, 0, 0), 0.1, lim, seg).status,
            PlanStatus::kTooShort);  // < min_duration
  EXPECT_EQ(plan_move_in(from, target, std::nan(""), lim, seg).status, PlanStatus::kInvalidInput);
  QuinticSegment<double> shortest;
  ASSERT_EQ(plan_move(from, target, lim, shortest).status, PlanStatus::kOk);
  EXPECT_EQ(plan_move_in(from, target, shortest.duration(), lim, seg).status, PlanStatus::kOk);
  EXPECT_EQ(plan_move_in(from, target, 0.97 * shortest.duration() / 1.05, lim, seg).status,
            PlanStatus::kTooShort);
}

// Cycles from the accepted (deferred) reply until the controller is back in `enabled`.
int timed_move_cycles(Rig& rig, const V& target, double duration, Refusal& refusal) {
  rig.inject = [duration](ControllerInput<double>& in) {
    if (in.command.type == CommandType::kMoveTo) in.command.duration = duration;
  };
  rig.step(CommandType::kMoveTo, target);
  rig.inject = nullptr;
  refusal = Refusal::kNone;
  if (rig.out.reply.valid) {
    refusal = rig.out.reply.refusal;
    return -1;
  }
  for (int k = 0; k < 200 && !rig.out.motion_reply.valid; ++k) rig.step();
  if (!rig.out.motion_reply.valid || !rig.out.motion_reply.accepted) {
    refusal = rig.out.motion_reply.refusal;
    return -1;
  }
  int n = 0;
  while (rig.out.mode == Mode::kMoving && n < 30000) {
    rig.step();
    ++n;
  }
  return n;
}

TEST(ControlMoveDuration, ControllerMoveTakesTheRequestedTime) {
  Rig rig(config());
  rig.plant.set_pose(V::Zero());
  rig.bring_up();
  ASSERT_EQ(rig.out.mode, Mode::kEnabled);
  Refusal why{};
  const int n = timed_move_cycles(rig, V(0.1, -0.05, 0.05), 2.5, why);
  ASSERT_GT(n, 0) << refusal_name(why);
  EXPECT_NEAR(n, 2500, 2) << "a 2.5 s move, 1 ms cycles";
  rig.run(500);
  EXPECT_LT(test::orientation_error(rig.plant.q(), V(0.1, -0.05, 0.05)), 0.01);
  // Without a duration the same distance back takes the shortest time, much less than 2.5 s.
  const int shortest = timed_move_cycles(rig, V::Zero(), 0.0, why);
  ASSERT_GT(shortest, 0) << refusal_name(why);
  EXPECT_LT(shortest, 1000);
}

TEST(ControlMoveDuration, ControllerRefusesADurationTheLimitsDoNotAllow) {
  Rig rig(config());
  rig.plant.set_pose(V::Zero());
  rig.bring_up();
  Refusal why{};
  EXPECT_EQ(timed_move_cycles(rig, V(0.5, 0.0, 0.0), 0.3, why), -1);
  EXPECT_EQ(why, Refusal::kDurationTooShort);
  EXPECT_EQ(rig.out.mode, Mode::kEnabled);
  EXPECT_EQ(timed_move_cycles(rig, V(0.1, 0.0, 0.0), -1.0, why), -1);
  EXPECT_EQ(why, Refusal::kInvalidArgument);
}

TEST(ControlTableUpload, RowsInOrderBuildTheSameSplineAsTheText) {
  Rig::Ctl ctl(config());
  ASSERT_EQ(ctl.table_begin().status, TableStatus::kOk);
  std::string text;
  for (int k = 0; k < 50; ++k) {
    const double t = 0.1 * k;
    const V q(0.2 * std::sin(t), 0.1 * std::cos(t) - 0.1, 0.05 * t / 5.0);
    ASSERT_EQ(ctl.table_push(t, q).status, TableStatus::kOk);
    text += std::to_string(t) + "," + std::to_string(q[0]) + "," + std::to_string(q[1]) + "," +
            std::to_string(q[2]) + "\n";
  }
  ASSERT_EQ(ctl.table_finish().status, TableStatus::kOk);
  ASSERT_TRUE(ctl.table().loaded());
  EXPECT_EQ(ctl.table().size(), 50u);
  const auto uploaded = ctl.table().sample(2.345);
  Rig::Ctl ref(config());
  ASSERT_EQ(ref.load_table(text).status, TableStatus::kOk);
  EXPECT_NEAR((ref.table().sample(2.345).q - uploaded.q).norm(), 0.0, 1e-5);
}

TEST(ControlTableUpload, RangeChecksNameTheRowAndLeaveNoTable) {
  Rig::Ctl ctl(config());
  ASSERT_EQ(ctl.table_begin().status, TableStatus::kOk);
  ASSERT_EQ(ctl.table_push(0.0, V::Zero()).status, TableStatus::kOk);
  const auto out = ctl.table_push(0.1, V(0.0, 0.0, 1.2));  // gamma 69 deg: outside Table 1
  EXPECT_EQ(out.status, TableStatus::kOutOfWorkspace);
  EXPECT_EQ(out.line, 2u);
  EXPECT_EQ(ctl.table_push(0.1, V(NAN, 0, 0)).status, TableStatus::kNotFinite);
  ctl.table_abort();
  EXPECT_FALSE(ctl.table().loaded());
  EXPECT_EQ(ctl.table_push(0.2, V::Zero()).status, TableStatus::kBusy);  // no upload open
  ASSERT_EQ(ctl.table_begin().status, TableStatus::kOk);
  ASSERT_EQ(ctl.table_push(0.0, V::Zero()).status, TableStatus::kOk);
  ASSERT_EQ(ctl.table_push(0.5, V::Zero()).status, TableStatus::kOk);
  ASSERT_EQ(ctl.table_push(0.5, V::Zero()).status, TableStatus::kOk);
  const auto fin = ctl.table_finish();
  EXPECT_EQ(fin.status, TableStatus::kTimeNotIncreasing);
  EXPECT_EQ(fin.line, 3u);
  EXPECT_FALSE(ctl.table().loaded());
  // More rows than the table holds.
  ASSERT_EQ(ctl.table_begin().status, TableStatus::kOk);
  for (std::size_t k = 0; k < Rig::Ctl::Table::capacity(); ++k)
    ASSERT_EQ(ctl.table_push(0.01 * static_cast<double>(k), V::Zero()).status, TableStatus::kOk);
  const auto over = ctl.table_push(100.0, V::Zero());
  EXPECT_EQ(over.status, TableStatus::kTooManyRows);
  EXPECT_EQ(over.line, Rig::Ctl::Table::capacity() + 1);
}

TEST(ControlTableUpload, AnOpenUploadCannotBeRun) {
  Rig rig(config());
  rig.plant.set_pose(V::Zero());
  rig.bring_up();
  ASSERT_EQ(rig.ctl.table_begin().status, TableStatus::kOk);
  ASSERT_EQ(rig.ctl.table_push(0.0, V::Zero()).status, TableStatus::kOk);
  ASSERT_EQ(rig.ctl.table_push(1.0, V(0.05, 0, 0)).status, TableStatus::kOk);
  rig.step(CommandType::kRunTable);
  EXPECT_EQ(rig.out.reply.refusal, Refusal::kNoTable);  // half uploaded: not playable
  ASSERT_EQ(rig.ctl.table_finish().status, TableStatus::kOk);
  rig.step(CommandType::kRunTable);
  for (int k = 0; k < 200 && !rig.out.motion_reply.valid; ++k) rig.step();
  ASSERT_TRUE(rig.out.motion_reply.valid);
  EXPECT_TRUE(rig.out.motion_reply.accepted) << refusal_name(rig.out.motion_reply.refusal);
  EXPECT_EQ(rig.ctl.table_begin().status, TableStatus::kBusy);  // the player reads the table
}

}  // namespace
}  // namespace hip::control
