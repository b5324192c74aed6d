// tests/app/test_operator_status.cpp: two operators on one bus, and what the status says, with
// the ControllerNode against three emulated drives in lockstep (node_rig.hpp).
//  - A jog stream that an e-stop stopped does not start the joint again after reset and enable
//    (jog_stream_guard.hpp): its frames are refused as kJogStreamStopped and nothing moves;
//    a new stream (after a pause longer than the keepalive timeout) starts a jog.
//  - StatusDrives says what is true of each drive: enabled, quick stop (powered, holding) and a
//    drive whose heartbeat is lost (its last state is flagged as no longer heard).
#include <gtest/gtest.h>

#include <cmath>

#include "tests/app/node_rig.hpp"

namespace hip::app::test {
namespace {

using canopen::cia402::State;
using control::Mode;
using host::Command;
using host::RefusalReason;

class OperatorTest : public ::testing::Test {
 protected:
  void bring_up() {
    ASSERT_TRUE(rig.start_up());
    rig.command(Command::kEnable, 1);
    ASSERT_TRUE(
        rig.run_until([&] { return rig.node().controller().mode() == Mode::kEnabled; }, 500));
  }
  // The stale client's stream: one frame every 20 periods (hipctl jog's 50 Hz), for `cycles`.
  void stream(int cycles) {
    for (int k = 0; k < cycles; ++k) {
      if (k % 20 == 0) rig.jog(control::JogFrame::kPlatform, 0.1, 0.0, 0.0, seq_++);
      rig.cycle();
    }
  }
  int refused_as_stopped() const {
    int n = 0;
    for (const HostReplyView& r : const_cast<NodeRig&>(rig).replies())
      if (r.command_id == host::id::kJogAxis && r.result == RefusalReason::kJogStreamStopped) ++n;
    return n;
  }
  std::uint8_t seq_ = 40;
  NodeRig rig;
};

TEST_F(OperatorTest, AStoppedJogStreamDoesNotResumeAfterEstopResetEnable) {
  bring_up();
  rig.jog(control::JogFrame::kPlatform, 0.1, 0.0, 0.0, seq_++);
  HostReplyView r;
  ASSERT_TRUE(rig.await_reply(host::id::kJogAxis, 40, r, 5));
  ASSERT_EQ(r.result, RefusalReason::kAccepted);
  stream(200);
  ASSERT_EQ(rig.node().controller().mode(), Mode::kMoving);
  // The other operator: e-stop, reset, enable, while the first one's stream goes on.
  rig.command(Command::kEmergencyStop, 200);
  stream(300);
  ASSERT_EQ(rig.node().controller().mode(), Mode::kFault);
  rig.command(Command::kFaultReset, 201);
  stream(20);
  rig.command(Command::kEnable, 202);
  stream(20);
  ASSERT_EQ(rig.node().controller().mode(), Mode::kEnabled);
  const double a = rig.node().output().q_estimate[0];
  rig.replies().clear();
  stream(500);
  EXPECT_EQ(rig.node().controller().mode(), Mode::kEnabled) << "the stale stream started a jog";
  EXPECT_NEAR(rig.node().output().q_estimate[0], a, 0.002) << "the joint moved unasked";
  EXPECT_GE(refused_as_stopped(), 20) << "each frame of the stopped stream is refused (25 sent)";
  // A fresh command: the stream paused beyond the keepalive timeout, then a new one starts.
  rig.run(250);
  const std::uint8_t fresh = seq_;
  rig.jog(control::JogFrame::kPlatform, 0.1, 0.0, 0.0, seq_++);
  ASSERT_TRUE(rig.await_reply(host::id::kJogAxis, fresh, r, 5));
  EXPECT_EQ(r.result, RefusalReason::kAccepted);
  stream(100);
  EXPECT_EQ(rig.node().controller().mode(), Mode::kMoving);
}

TEST_F(OperatorTest, AJogEndedByItsOwnStopMayBeFollowedAtOnce) {
  bring_up();
  rig.jog(control::JogFrame::kPlatform, 0.1, 0.0, 0.0, seq_++);
  stream(100);
  rig.command(Command::kHold, 150);
  HostReplyView r;
  ASSERT_TRUE(rig.await_reply(host::id::kCommand, 150, r, 5));
  ASSERT_TRUE(
      rig.run_until([&] { return rig.node().controller().mode() == Mode::kEnabled; }, 1000));
  const std::uint8_t next = seq_;
  rig.jog(control::JogFrame::kPlatform, 0.1, 0.0, 0.0, seq_++);
  ASSERT_TRUE(rig.await_reply(host::id::kJogAxis, next, r, 5));
  EXPECT_EQ(r.result, RefusalReason::kAccepted);
}

TEST_F(OperatorTest, StatusDrivesSaysWhatEachDriveIs) {
  ASSERT_TRUE(rig.start_up());
  rig.run(10);
  for (auto d : rig.node().status().drive_state)
    EXPECT_EQ(d, static_cast<std::uint8_t>(control::DriveStatus::kDisabled));
  bring_up();
  rig.run(10);
  for (auto d : rig.node().status().drive_state)
    EXPECT_EQ(d, static_cast<std::uint8_t>(control::DriveStatus::kEnabled));
  EXPECT_EQ(rig.node().status().recovery, control::FaultCode::kNone);
  EXPECT_GT(rig.node().status().singularity_margin, 0.1);  // home is far from both singularities
  // Drive 2 dies: its last statusword said enabled; the status says it is no longer heard.
  rig.kill_drive(1);
  rig.run(100);  // beyond the master's heartbeat consumer timeout
  const auto& s = rig.node().status();
  EXPECT_EQ(s.drive_state[1] & 0x0F, static_cast<std::uint8_t>(control::DriveStatus::kEnabled))
      << "the last one heard";
  EXPECT_NE(s.drive_state[1] & host::kDriveHeartbeatLost, 0u);
  EXPECT_EQ(s.drive_state[0] & host::kDriveHeartbeatLost, 0u);
  // Feedback from drive 2 is missing: the quick stop reaction; the two live drives are powered,
  // holding, and say so (they were "disabled" in the old drive flags).
  ASSERT_EQ(rig.node().controller().mode(), Mode::kFault);
  EXPECT_TRUE(rig.drive(0).state() == State::kQuickStopActive);
  EXPECT_EQ(s.drive_state[0], static_cast<std::uint8_t>(control::DriveStatus::kQuickStop));
  EXPECT_EQ(s.drive_state[2], static_cast<std::uint8_t>(control::DriveStatus::kQuickStop));
}

}  // namespace
}  // namespace hip::app::test
