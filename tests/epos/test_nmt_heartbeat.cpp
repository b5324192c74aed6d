// tests/epos/test_nmt_heartbeat.cpp: NMT slave (boot-up, commands, node addressing, resets),
// heartbeat producer 1017, consumer 1016 with the 6007 reaction (EMCY 0x8130, the Quick stop
// command with the 605A reaction: 6 holds in Quick stop active, 2 disables at rest), EMCY
// producer with error register 1001 and error history 1003, SYNC length check.
#include <cmath>
#include <cstdlib>

#include "tests/epos/drive_harness.hpp"

namespace hip::sim::epos::test {
namespace {

namespace od = canopen::od;
using State = canopen::cia402::State;
using canopen::NmtCommand;
using canopen::NmtState;

std::uint16_t u16(const hal::CanFrame& f) {
  return static_cast<std::uint16_t>(f.data[0] | (f.data[1] << 8));
}

TEST(EposNmt, BootUpThenPreOperational) {
  FrameQueue out;
  Epos4Drive d(7, out);
  d.power_on(0);
  ASSERT_EQ(out.frames.size(), 1u);
  EXPECT_EQ(out.frames[0].id, 0x707u);
  EXPECT_EQ(out.frames[0].len, 1);
  EXPECT_EQ(out.frames[0].data[0], 0x00);
  EXPECT_EQ(d.nmt_state(), NmtState::kPreOperational);
}

TEST(EposNmt, CommandsAndAddressing) {
  Harness h(3);
  h.nmt(NmtCommand::kStart, 4);  // another node
  EXPECT_EQ(h.drive.nmt_state(), NmtState::kPreOperational);
  h.nmt(NmtCommand::kStart, 3);
  EXPECT_EQ(h.drive.nmt_state(), NmtState::kOperational);
  h.nmt(NmtCommand::kStop, 0);  // all nodes
  EXPECT_EQ(h.drive.nmt_state(), NmtState::kStopped);
  h.nmt(NmtCommand::kEnterPreOperational, 3);
  EXPECT_EQ(h.drive.nmt_state(), NmtState::kPreOperational);
  h.send(0x000, {0x01});        // wrong DLC: ignored
  h.send(0x000, {0x55, 0x03});  // unknown command: ignored
  EXPECT_EQ(h.drive.nmt_state(), NmtState::kPreOperational);
}

TEST(EposNmt, ResetCommunicationKeepsApplicationValues) {
  Harness h;
  ASSERT_EQ(h.write(od::kProducerHeartbeat, 50, 2), 0u);
  ASSERT_EQ(h.write(od::kFollowingErrorWindow, 777, 4), 0u);
  h.take();
  h.nmt(NmtCommand::kResetCommunication);
  auto f = h.take_id(0x701);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].data[0], 0x00);
  EXPECT_EQ(h.read(od::kProducerHeartbeat), 0u);
  EXPECT_EQ(h.read(od::kFollowingErrorWindow), 777u);
  h.nmt(NmtCommand::kResetNode);
  h.step();
  EXPECT_EQ(h.read(od::kFollowingErrorWindow), 2000u);
  EXPECT_EQ(h.drive.last_transition(), 1);  // the application restarted: 0 then 1 at the step
}

TEST(EposHeartbeat, ProducerPeriodAndState) {
  Harness h;
  ASSERT_EQ(h.write(od::kProducerHeartbeat, 10, 2), 0u);
  h.take();
  h.run_ms(35);
  auto f = h.take_id(0x701);
  ASSERT_EQ(f.size(), 3u);
  EXPECT_EQ(f[0].data[0], 0x7F);
  EXPECT_EQ(f[1].timestamp - f[0].timestamp, 10'000'000);
  h.nmt(NmtCommand::kStart);
  h.run_ms(10);
  f = h.take_id(0x701);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].data[0], 0x05);
}

class EposHeartbeatLoss : public ::testing::Test {
 protected:
  // Drive in CSV at speed, consuming the master (node 0x7E here) at 50 ms.
  void SetUp() override {
    ASSERT_EQ(h.write(od::kModesOfOperation, 9, 1), 0u);
    ASSERT_EQ(h.write(0x1016, 1, canopen::consumer_heartbeat_entry(0x7E, 50), 4), 0u);
    h.nmt(NmtCommand::kStart);
    h.controlword(0x06);
    h.controlword(0x0F);
    ASSERT_EQ(h.write(od::kTargetVelocity, 2000, 4), 0u);
    for (int i = 0; i < 30; ++i) {
      h.send(0x77E, {0x05});
      h.run_ms(10);
    }
    ASSERT_EQ(h.drive.state(), State::kOperationEnabled);
    ASSERT_GT(h.motor.velocity_rad_s(), 150.0);
    h.take();
  }
  Harness h;
};

TEST_F(EposHeartbeatLoss, Emcy8130ThenQuickStopThenHoldWith605A6) {
  h.run_ms(39);                          // the last heartbeat came 10 ms before: 49 ms without one
  EXPECT_TRUE(h.take_id(0x81).empty());  // not yet
  h.run_ms(2);
  auto e = h.take_id(0x81);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(u16(e[0]), 0x8130);
  EXPECT_EQ(e[0].data[2], 0x11);
  EXPECT_EQ(h.drive.state(), State::kQuickStopActive);
  EXPECT_EQ(h.drive.last_transition(), 11);
  h.run_ms(50);  // ramping down at 10000 rpm/s from 2000 rpm: 1500 rpm after 50 ms
  EXPECT_EQ(h.drive.state(), State::kQuickStopActive);
  EXPECT_NEAR(h.motor.velocity_rad_s() * 60 / 6.283185307, 1500, 60);
  h.run_ms(300);
  // 605A = 6: at rest, and it stays in Quick stop active with the power stage on, holding.
  EXPECT_EQ(h.drive.state(), State::kQuickStopActive);
  EXPECT_TRUE(h.drive.last_command().power_stage_enabled);
  EXPECT_LT(std::abs(h.motor.velocity_rad_s()), 0.1);
  EXPECT_TRUE(h.drive.statusword() & canopen::cia402::sw::kTargetReached);
  const auto held = h.drive.position_counts();
  h.run_ms(1000);
  EXPECT_EQ(h.drive.state(), State::kQuickStopActive);
  EXPECT_LE(std::llabs(h.drive.position_counts() - held), 1);
  // History and register.
  EXPECT_EQ(h.read(0x1003, 0), 1u);
  EXPECT_EQ(h.read(0x1003, 1), 0x8130u);
  EXPECT_EQ(h.read(od::kErrorRegister), 0x11u);
}

TEST_F(EposHeartbeatLoss, QuickStopOption2DisablesAtRest) {
  ASSERT_EQ(h.write(od::kQuickStopOption, 2, 2), 0u);
  h.take();
  h.run_ms(51);
  ASSERT_EQ(h.drive.state(), State::kQuickStopActive);
  h.run_ms(300);
  EXPECT_EQ(h.drive.state(), State::kSwitchOnDisabled);
  EXPECT_EQ(h.drive.last_transition(), 12);
  EXPECT_FALSE(h.drive.last_command().power_stage_enabled);
}

TEST_F(EposHeartbeatLoss, TheLostMastersControlwordIsNoCommand) {
  h.run_ms(51);
  ASSERT_EQ(h.drive.state(), State::kQuickStopActive);
  h.run_ms(300);  // 6040 still holds the lost master's 0x000F: no transition 16 from it
  EXPECT_EQ(h.drive.state(), State::kQuickStopActive);
  h.controlword(0x0F);  // a master sends Enable operation: 16, the power stage never went off
  EXPECT_EQ(h.drive.state(), State::kOperationEnabled);
  EXPECT_EQ(h.drive.last_transition(), 16);
}

TEST_F(EposHeartbeatLoss, Option1IsAFault) {
  ASSERT_EQ(h.write(od::kAbortConnectionOption, 1, 2), 0u);
  h.take();
  h.run_ms(51);
  EXPECT_EQ(h.drive.state(), State::kFaultReactionActive);
  EXPECT_EQ(h.read(od::kErrorCode), 0x8130u);
  h.run_ms(400);
  EXPECT_EQ(h.drive.state(), State::kFault);
}

TEST_F(EposHeartbeatLoss, InjectedLossDropsTheMastersHeartbeats) {
  h.drive.inject(Fault::kHeartbeatLoss);
  for (int i = 0; i < 6; ++i) {
    h.send(0x77E, {0x05});
    h.run_ms(10);
  }
  auto e = h.take_id(0x81);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(u16(e[0]), 0x8130);
  EXPECT_EQ(h.drive.state(), State::kQuickStopActive);
}

TEST(EposEmcy, HistoryClearsWithZero) {
  Harness h;
  h.drive.inject(Fault::kOvervoltage);
  h.step(2);
  h.drive.inject(Fault::kOvervoltage, false);
  h.controlword(0x80);
  h.drive.inject(Fault::kUndervoltage);
  h.step(2);
  EXPECT_EQ(h.read(0x1003, 0), 2u);
  EXPECT_EQ(h.read(0x1003, 1), 0x3220u);  // newest first
  EXPECT_EQ(h.read(0x1003, 2), 0x3210u);
  EXPECT_EQ(h.read(od::kErrorRegister), 0x05u);  // generic + voltage
  EXPECT_EQ(h.write(0x1003, 0, 0, 1), 0u);
  EXPECT_EQ(h.read(0x1003, 0), 0u);
  EXPECT_EQ(h.read(0x1003, 1), 0u);
}

TEST(EposEmcy, NoEmcyInStoppedButRecorded) {
  Harness h;
  h.nmt(NmtCommand::kStop);
  h.take();
  h.drive.inject(Fault::kEncoderLoss);
  h.step(2);
  EXPECT_TRUE(h.take_id(0x81).empty());
  EXPECT_EQ(h.drive.state(), State::kFault);
  h.nmt(NmtCommand::kEnterPreOperational);
  EXPECT_EQ(h.read(0x1003, 1), 0x7320u);
}

TEST(EposSync, NonEmptySyncIsRejectedWithEmcy8240) {
  Harness h;
  h.nmt(NmtCommand::kStart);
  h.take();
  h.send(0x080, {0x01});
  auto e = h.take_id(0x81);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(u16(e[0]), 0x8240);
  EXPECT_EQ(h.drive.syncs(), 0u);
  h.sync();
  EXPECT_EQ(h.drive.syncs(), 1u);
}

}  // namespace
}  // namespace hip::sim::epos::test
