// tests/app/test_step_command.cpp: the step command (HostCommand 11,
// firmware/control/hold_step.hpp) in the controller node against three emulated EPOS4 drives in
// lockstep: refused before the drives are enabled, for a motor or a step outside the limits, while
// a move runs and for a step that leaves the workspace; admitted while enabled and holding, it
// steps the one motor's desired angle by the step (the others keep theirs), the controller stays in
// its hold there, and the measured angle follows into the settling band.
#include <gtest/gtest.h>

#include <cmath>

#include "firmware/control/hold_step.hpp"
#include "firmware/control/workspace_check.hpp"
#include "firmware/model/kinematics.hpp"
#include "firmware/model/workspace.hpp"
#include "node_rig.hpp"

namespace hip::app {
namespace {

using control::Mode;
using host::Command;
using host::RefusalReason;
using test::HostReplyView;
using test::NodeRig;

class StepCommandTest : public ::testing::Test {
 protected:
  void bring_up() {
    ASSERT_TRUE(rig.start_up());
    EXPECT_EQ(step(1, 200, 1).result, RefusalReason::kWrongMode);  // ready: not enabled
    rig.command(Command::kEnable, 2);
    HostReplyView r;
    ASSERT_TRUE(rig.await_reply(host::id::kCommand, 2, r));
    ASSERT_EQ(r.result, RefusalReason::kAccepted);
    ASSERT_TRUE(
        rig.run_until([&] { return rig.node().controller().mode() == Mode::kEnabled; }, 500));
    rig.run(200);
  }
  HostReplyView step(int motor, int counts, std::uint8_t seq) {
    rig.command(Command::kStep, seq, host::step_arg(motor, static_cast<std::int16_t>(counts)));
    HostReplyView r;
    EXPECT_TRUE(rig.await_reply(host::id::kCommand, seq, r)) << "no reply to the step " << int(seq);
    return r;
  }
  model::Vec3<double> theta_desired() {
    const auto& t = rig.node().output().telemetry;
    return {t.theta_desired[0], t.theta_desired[1], t.theta_desired[2]};
  }
  NodeRig rig;
};

TEST(StepArg, CarriesMotorAndSignedStep) {
  for (int motor : {1, 2, 3})
    for (int counts : {1, -1, 200, -2000, 8191, -8192}) {
      const std::uint16_t a = host::step_arg(motor, static_cast<std::int16_t>(counts));
      EXPECT_EQ(host::step_motor(a), motor);
      EXPECT_EQ(host::step_counts(a), counts);
    }
}

TEST_F(StepCommandTest, StepsOneMotorsHeldAngleAndHolds) {
  bring_up();
  const model::Vec3<double> before = theta_desired();
  ASSERT_EQ(step(2, 200, 10).result, RefusalReason::kAccepted);  // 0.02 rad
  rig.run(2);
  const model::Vec3<double> after = theta_desired();
  EXPECT_NEAR(after(1) - before(1), 0.02, 1e-6);
  EXPECT_NEAR(after(0), before(0), 1e-6);
  EXPECT_NEAR(after(2), before(2), 1e-6);
  rig.run(800);
  EXPECT_EQ(rig.node().controller().mode(), Mode::kEnabled);  // still its hold, at the new pose
  EXPECT_EQ(rig.node().controller().supervisor().count(), 0);
  const auto& t = rig.node().output().telemetry;
  EXPECT_NEAR(t.theta[1], after(1), 2 * M_PI / 4096);  // within a count of the stepped angle
  ASSERT_EQ(step(2, -200, 11).result, RefusalReason::kAccepted);  // and back
  rig.run(2);
  EXPECT_NEAR(theta_desired()(1), before(1), 1e-6);
}

TEST_F(StepCommandTest, RefusesOutsideTheLimits) {
  bring_up();
  const HostReplyView big = step(1, 2001, 20);  // 0.2001 rad > kMaxHoldStep
  EXPECT_EQ(big.result, RefusalReason::kOutOfRange);
  EXPECT_EQ(big.signal(), host::signal_index(host::id::kCommand, "arg"));
  EXPECT_EQ(step(0, 100, 21).result, RefusalReason::kOutOfRange);  // no motor 0
  EXPECT_EQ(step(3, 0, 22).result, RefusalReason::kOutOfRange);    // no step
  rig.move(0.0, 0.05, 0.0, 23, 0.5);
  ASSERT_TRUE(rig.run_until([&] { return rig.node().controller().mode() == Mode::kMoving; }, 200));
  EXPECT_EQ(step(1, 100, 24).result, RefusalReason::kWrongMode);  // not idle
}

TEST_F(StepCommandTest, RefusesAStepOutOfTheWorkspace) {
  bring_up();
  const auto edge = rig.node().controller().config().workspace;
  rig.move(0.0, edge.beta_max - 0.03, 0.0, 30, 1.0);
  ASSERT_TRUE(rig.run_until([&] { return rig.node().controller().mode() == Mode::kMoving; }, 200));
  ASSERT_TRUE(
      rig.run_until([&] { return rig.node().controller().mode() == Mode::kEnabled; }, 3000));
  rig.run(100);
  // A motor and direction whose full step leaves the workspace from there (by the model).
  const model::Vec3<Real> q = rig.node().controller().desired().q;
  int motor = 0, sign = 0;
  for (int m = 1; m <= 3 && motor == 0; ++m)
    for (int s : {1, -1}) {
      const auto target = control::hold_step_target(q, m, static_cast<Real>(s * 0.2));
      const auto fk = model::forward_kinematics(target.theta, q, 50);
      if (fk.status == model::KinStatus::kOk && !control::within_workspace(edge, fk.q)) {
        motor = m;
        sign = s;
        break;
      }
    }
  ASSERT_NE(motor, 0) << "no step of 0.2 rad leaves the workspace from beta_max - 0.03";
  EXPECT_EQ(step(motor, sign * 2000, 31).result, RefusalReason::kOutOfWorkspace);
  EXPECT_EQ(rig.node().controller().mode(), Mode::kEnabled);
}

}  // namespace
}  // namespace hip::app
