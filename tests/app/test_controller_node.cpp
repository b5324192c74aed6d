// tests/app/test_controller_node.cpp: the ControllerNode against three emulated EPOS4 drives in
// lockstep (node_rig.hpp): start-up configures the drives, every host command gets the right
// reply, refusals say why, and the safety reactions reach the drives' statuswords.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <map>

#include "firmware/control/fault_codes.hpp"
#include "tests/app/node_rig.hpp"

namespace hip::app::test {
namespace {

using canopen::cia402::State;
using control::FaultCode;
using control::Mode;
using host::Command;
using host::RefusalReason;

// Start-up and enable: the fixture most tests begin from.
class NodeTest : public ::testing::Test {
 protected:
  void bring_up() {
    ASSERT_TRUE(rig.start_up()) << "master phase "
                                << canopen::master_phase_name(rig.node().master().phase());
    rig.command(Command::kEnable, 1);
    HostReplyView r;
    ASSERT_TRUE(rig.await_reply(host::id::kCommand, 1, r));
    ASSERT_EQ(r.result, RefusalReason::kAccepted);
    ASSERT_TRUE(
        rig.run_until([&] { return rig.node().controller().mode() == Mode::kEnabled; }, 500));
    ASSERT_TRUE(rig.drives_in(State::kOperationEnabled));
  }
  HostReplyView reply(std::uint32_t id, std::uint8_t seq, int max = 200) {
    HostReplyView r;
    EXPECT_TRUE(rig.await_reply(id, seq, r, max)) << "no reply to " << id << " seq " << int(seq);
    return r;
  }
  NodeRig rig;
};

TEST_F(NodeTest, StartUpConfiguresAndEnablesAllThreeDrives) {
  ASSERT_TRUE(rig.start_up());
  EXPECT_TRUE(rig.node().master().operational());
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(rig.drive(i).nmt_state(), canopen::NmtState::kOperational) << i;
    EXPECT_EQ(rig.drive(i).encoder_counts_per_turn(), 4096) << i;  // 3010:01 configured = 1024
    EXPECT_EQ(rig.drive(i).state(), State::kSwitchOnDisabled) << i;
  }
  rig.command(Command::kEnable, 7);
  EXPECT_EQ(reply(host::id::kCommand, 7).result, RefusalReason::kAccepted);
  ASSERT_TRUE(rig.run_until([&] { return rig.node().controller().mode() == Mode::kEnabled; }, 500));
  EXPECT_TRUE(rig.drives_in(State::kOperationEnabled));
  // Holding at home: the bare rotors stay put within a few encoder counts.
  rig.run(500);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_LT(std::abs(rig.motor(i).angle_rad()), 0.01) << i;
  EXPECT_EQ(rig.node().controller().mode(), Mode::kEnabled);
  EXPECT_EQ(rig.node().controller().supervisor().count(), 0u);
}

TEST_F(NodeTest, CommandsBeforeTheDrivesAreConfiguredAreRefused) {
  rig.run(2);
  rig.command(Command::kEnable, 3);
  const HostReplyView r = reply(host::id::kCommand, 3, 5);
  EXPECT_EQ(r.result, RefusalReason::kWrongMode);
  EXPECT_EQ(r.control_refusal(), static_cast<std::uint8_t>(control::Refusal::kNotConfigured));
}

TEST_F(NodeTest, DisableAndReenable) {
  bring_up();
  rig.command(Command::kDisable, 2);
  EXPECT_EQ(reply(host::id::kCommand, 2).result, RefusalReason::kAccepted);
  ASSERT_TRUE(rig.run_until([&] { return rig.drives_in(State::kSwitchOnDisabled); }, 200));
  EXPECT_EQ(rig.node().controller().mode(), Mode::kReady);
  rig.command(Command::kEnable, 3);
  EXPECT_EQ(reply(host::id::kCommand, 3).result, RefusalReason::kAccepted);
  EXPECT_TRUE(rig.run_until([&] { return rig.drives_in(State::kOperationEnabled); }, 500));
  // Enable while enabled says why.
  rig.command(Command::kEnable, 4);
  const HostReplyView r = reply(host::id::kCommand, 4);
  EXPECT_EQ(r.result, RefusalReason::kWrongMode);
  EXPECT_EQ(r.control_refusal(), static_cast<std::uint8_t>(control::Refusal::kAlreadyEnabled));
}

TEST_F(NodeTest, EmergencyStopHoldsWithTheDrivesEnabledAndBlocksMotionUntilReset) {
  bring_up();
  rig.command(Command::kEmergencyStop, 9);
  EXPECT_EQ(reply(host::id::kCommand, 9).result, RefusalReason::kAccepted);
  rig.run(5);
  EXPECT_EQ(rig.node().controller().mode(), Mode::kFault);
  // The hold reaction (fault_codes.hpp): the drives stay in Operation enabled, holding.
  EXPECT_TRUE(rig.drives_in(State::kOperationEnabled));
  // Enable while faulted: refused, the reply names the fault.
  rig.command(Command::kEnable, 10);
  const HostReplyView r = reply(host::id::kCommand, 10);
  EXPECT_EQ(r.result, RefusalReason::kFaultActive);
  EXPECT_EQ(r.fault(), static_cast<std::uint8_t>(FaultCode::kEmergencyStop));
  rig.run(100);
  EXPECT_TRUE(rig.drives_in(State::kOperationEnabled)) << "held until reset";
  EXPECT_EQ(rig.node().controller().mode(), Mode::kFault);
  // Reset: back to enabled at once, the drives never left Operation enabled.
  rig.command(Command::kFaultReset, 11);
  EXPECT_EQ(reply(host::id::kCommand, 11).result, RefusalReason::kAccepted);
  rig.run(2);
  EXPECT_EQ(rig.node().controller().mode(), Mode::kEnabled);
  EXPECT_TRUE(rig.drives_in(State::kOperationEnabled));
}

TEST_F(NodeTest, DriveEmcyFaultsEnableIsRefusedUntilResetAfterTheCauseClears) {
  bring_up();
  rig.drive(1).inject(sim::epos::Fault::kUndervoltage);
  ASSERT_TRUE(rig.run_until([&] { return rig.node().controller().mode() == Mode::kFault; }, 50));
  EXPECT_EQ(rig.node().controller().supervisor().fault(0).code, FaultCode::kDriveEmcy);
  ASSERT_TRUE(rig.run_until([&] { return rig.drive(1).state() == State::kFault; }, 100));
  rig.command(Command::kEnable, 20);
  EXPECT_EQ(reply(host::id::kCommand, 20).result, RefusalReason::kFaultActive);
  rig.drive(1).inject(sim::epos::Fault::kUndervoltage, false);
  rig.command(Command::kFaultReset, 21);
  EXPECT_EQ(reply(host::id::kCommand, 21).result, RefusalReason::kAccepted);
  // The drive's fault is reset through the master; the old EMCY does not fault again.
  ASSERT_TRUE(rig.run_until([&] { return rig.drive(1).state() == State::kSwitchOnDisabled; }, 500))
      << "drive " << canopen::cia402::state_name(rig.drive(1).state()) << " master sees "
      << canopen::cia402::state_name(rig.node().master().feedback(1).state) << " error "
      << rig.node().master().drive(1).error().name() << " cw "
      << rig.node().master().drive(1).controlword() << " mode "
      << control::mode_name(rig.node().controller().mode()) << " request "
      << int(rig.node().output().drive[1]);
  rig.run(20);
  EXPECT_EQ(rig.node().controller().mode(), Mode::kReady);
  rig.command(Command::kEnable, 22);
  EXPECT_EQ(reply(host::id::kCommand, 22).result, RefusalReason::kAccepted);
  EXPECT_TRUE(rig.run_until([&] { return rig.drives_in(State::kOperationEnabled); }, 500));
}

TEST_F(NodeTest, MoveOutsideTheWorkspaceIsRefusedAndAMoveInsideRuns) {
  bring_up();
  rig.move(0.0, 1.5, 0.0, 30);  // beta = 86 degrees: far outside Table 1's range
  const HostReplyView r = reply(host::id::kMove, 30);
  EXPECT_EQ(r.result, RefusalReason::kOutOfWorkspace);
  EXPECT_EQ(r.control_refusal(), static_cast<std::uint8_t>(control::Refusal::kOutOfWorkspace));
  rig.move(0.3, 0.0, 0.0, 31, 0.1);  // 0.3 rad in 0.1 s: beyond the velocity limit
  const HostReplyView d = reply(host::id::kMove, 31);
  EXPECT_EQ(d.result, RefusalReason::kOutOfRange);
  EXPECT_EQ(d.control_refusal(), static_cast<std::uint8_t>(control::Refusal::kDurationTooShort));
  EXPECT_EQ(d.signal(), 0);  // the duration came in the move duration command, not in HostMove
  rig.move(0.05, -0.03, 0.02, 32);
  EXPECT_EQ(reply(host::id::kMove, 32).result, RefusalReason::kAccepted);
  EXPECT_EQ(rig.node().controller().mode(), Mode::kMoving);
  ASSERT_TRUE(
      rig.run_until([&] { return rig.node().controller().mode() == Mode::kEnabled; }, 10000));
  rig.run(300);
  const auto q = rig.node().output().q_estimate;
  EXPECT_NEAR(q[0], 0.05, 0.01);
  EXPECT_NEAR(q[1], -0.03, 0.01);
  EXPECT_NEAR(q[2], 0.02, 0.01);
}

TEST_F(NodeTest, MoveWithADurationTakesThatLong) {
  bring_up();
  rig.move(0.08, -0.04, 0.03, 33, 1.5);
  EXPECT_EQ(reply(host::id::kMove, 33).result, RefusalReason::kAccepted);
  ASSERT_EQ(rig.node().controller().mode(), Mode::kMoving);
  int cycles = 0;
  while (rig.node().controller().mode() == Mode::kMoving && cycles < 5000) {
    rig.cycle();
    ++cycles;
  }
  EXPECT_NEAR(cycles, 1500, 3) << "move duration 1.5 s at 1 ms per cycle";
  rig.run(300);
  const auto q = rig.node().output().q_estimate;
  EXPECT_NEAR(q[0], 0.08, 0.01);
  EXPECT_NEAR(q[1], -0.04, 0.01);
  EXPECT_NEAR(q[2], 0.03, 0.01);
}

// A table upload as hipctl sends it: begin, per row HostTableTime + HostTablePose (one frame per
// cycle), finish. `skip_row` leaves a row's pose out (a lost frame), `bad_row` puts a pose
// outside the workspace.
class TableUploadTest : public NodeTest {
 protected:
  HostReplyView upload(int rows, std::uint8_t seq, int skip_row = -1, int bad_row = -1) {
    rig.command(Command::kTableBegin, seq, static_cast<std::uint16_t>(rows));
    const HostReplyView b = reply(host::id::kCommand, seq);
    EXPECT_EQ(b.result, RefusalReason::kAccepted);
    for (int k = 0; k < rows; ++k) {
      const double t = 0.02 * k;
      hal::CanFrame ft = rig.frame(host::id::kTableTime);
      rig.set(ft, "row", k);
      rig.set(ft, "t", t);
      rig.send(ft);
      rig.cycle();
      if (k == skip_row) continue;
      hal::CanFrame fp = rig.frame(host::id::kTablePose);
      rig.set(fp, "row", k);
      rig.set(fp, "alpha", 0.1 * std::sin(2.0 * t));
      rig.set(fp, "beta", k == bad_row ? 1.2 : -0.05 * t);
      rig.set(fp, "gamma", 0.02);
      rig.send(fp);
      rig.cycle();
    }
    rig.command(Command::kTableFinish, static_cast<std::uint8_t>(seq + 1),
                static_cast<std::uint16_t>(rows));
    return reply(host::id::kCommand, static_cast<std::uint8_t>(seq + 1));
  }
  static unsigned table_status(const HostReplyView& r) { return r.detail & 0xFF; }
  static unsigned table_row(const HostReplyView& r) { return r.detail >> 16; }
};

TEST_F(TableUploadTest, UploadedTableLoadsAndRuns) {
  bring_up();
  const HostReplyView fin = upload(100, 60);
  ASSERT_EQ(fin.result, RefusalReason::kAccepted) << "table status " << table_status(fin);
  EXPECT_EQ(rig.node().controller().table().size(), 100u);
  EXPECT_NEAR(rig.node().controller().table().duration(), 1.98, 1e-6);
  EXPECT_NEAR(rig.node().controller().table().sample(0.5).q[0], 0.1 * std::sin(1.0), 2e-4);
  rig.command(Command::kRunTrajectory, 62, 1);
  EXPECT_EQ(reply(host::id::kCommand, 62, 2000).result, RefusalReason::kAccepted);
  EXPECT_EQ(rig.node().controller().mode(), Mode::kMoving);
  EXPECT_TRUE(
      rig.run_until([&] { return rig.node().controller().mode() == Mode::kEnabled; }, 8000));
  EXPECT_NEAR(rig.node().output().q_estimate[2], 0.02, 0.01);
}

TEST_F(TableUploadTest, ALostFrameOrAPoseOutsideTheWorkspaceIsRefusedWithTheRow) {
  bring_up();
  const HostReplyView lost = upload(20, 70, 7);
  EXPECT_EQ(lost.result, RefusalReason::kMalformed);
  EXPECT_EQ(table_status(lost), static_cast<unsigned>(control::TableStatus::kRowMissing));
  EXPECT_EQ(table_row(lost), 8u);
  EXPECT_FALSE(rig.node().controller().table().loaded());
  const HostReplyView bad = upload(20, 72, -1, 12);
  EXPECT_EQ(bad.result, RefusalReason::kOutOfWorkspace);
  EXPECT_EQ(table_status(bad), static_cast<unsigned>(control::TableStatus::kOutOfWorkspace));
  EXPECT_EQ(table_row(bad), 13u);
  rig.command(Command::kRunTrajectory, 74, 1);
  EXPECT_EQ(reply(host::id::kCommand, 74).control_refusal(),
            static_cast<std::uint8_t>(control::Refusal::kNoTable));
  // Row counts outside 2..1024 are refused at begin; a finish without a begin is out of turn.
  rig.command(Command::kTableBegin, 75, 1025);
  EXPECT_EQ(reply(host::id::kCommand, 75).result, RefusalReason::kOutOfRange);
  rig.command(Command::kTableFinish, 76, 10);
  EXPECT_EQ(reply(host::id::kCommand, 76).result, RefusalReason::kWrongMode);
}

TEST_F(NodeTest, JogRunsWithKeepaliveAndHoldsWhenTheKeepaliveStops) {
  bring_up();
  rig.jog(control::JogFrame::kPlatform, 0.1, 0.0, 0.0, 40);
  EXPECT_EQ(reply(host::id::kJogAxis, 40).result, RefusalReason::kAccepted);
  for (int k = 0; k < 300; ++k) {
    if (k % 20 == 0)
      rig.jog(control::JogFrame::kPlatform, 0.1, 0.0, 0.0, static_cast<std::uint8_t>(41 + k / 20));
    rig.cycle();
  }
  EXPECT_EQ(rig.node().controller().mode(), Mode::kMoving);
  EXPECT_GT(rig.node().output().q_estimate[0], 0.015);  // ~0.1 rad/s for ~0.3 s, minus the ramp
  // Setpoints of a running jog are not answered (they stream).
  HostReplyView none;
  EXPECT_FALSE(rig.await_reply(host::id::kJogAxis, 45, none, 0));
  // A rate beyond the jog limit is refused and says which signal.
  rig.jog(control::JogFrame::kPlatform, 5.0, 0.0, 0.0, 90);
  const HostReplyView big = reply(host::id::kJogAxis, 90, 3);
  EXPECT_EQ(big.result, RefusalReason::kOutOfRange);
  EXPECT_EQ(big.signal(), 2);  // "rate1"
  // The host goes quiet: the keepalive fault latches with the hold reaction, the drives stay
  // enabled, and the motion stops.
  ASSERT_TRUE(rig.run_until([&] { return rig.node().controller().mode() == Mode::kFault; }, 400));
  EXPECT_EQ(rig.node().controller().supervisor().fault(0).code, FaultCode::kHostKeepaliveLost);
  rig.run(500);
  EXPECT_TRUE(rig.drives_in(State::kOperationEnabled));
  const double a = rig.node().output().q_estimate[0];
  rig.run(200);
  EXPECT_NEAR(rig.node().output().q_estimate[0], a, 0.002) << "no motion after the keepalive fault";
  // Disable reaches the drives.
  rig.command(Command::kDisable, 91);
  EXPECT_EQ(reply(host::id::kCommand, 91).result, RefusalReason::kAccepted);
  EXPECT_TRUE(rig.run_until([&] { return rig.drives_in(State::kSwitchOnDisabled); }, 200));
}

TEST_F(NodeTest, RunTrajectoryAndHold) {
  bring_up();
  rig.command(Command::kRunTrajectory, 50, 7);  // no trajectory 7
  EXPECT_EQ(reply(host::id::kCommand, 50).result, RefusalReason::kOutOfRange);
  rig.command(Command::kRunTrajectory, 51, 1);  // table: none loaded
  const HostReplyView t = reply(host::id::kCommand, 51);
  EXPECT_EQ(t.result, RefusalReason::kWrongMode);
  EXPECT_EQ(t.control_refusal(), static_cast<std::uint8_t>(control::Refusal::kNoTable));
  rig.command(Command::kRunTrajectory, 52, 0);  // the paper's eq. 36
  EXPECT_EQ(reply(host::id::kCommand, 52, 2000).result, RefusalReason::kAccepted);
  EXPECT_EQ(rig.node().controller().mode(), Mode::kMoving);
  rig.run(500);
  EXPECT_GT(rig.node().status().progress, 0.4);
  rig.command(Command::kHold, 53);
  EXPECT_EQ(reply(host::id::kCommand, 53).result, RefusalReason::kAccepted);
  EXPECT_TRUE(
      rig.run_until([&] { return rig.node().controller().mode() == Mode::kEnabled; }, 5000));
}

TEST_F(NodeTest, GainsAreRangeCheckedAndOnlyChangedWhileDisabled) {
  ASSERT_TRUE(rig.start_up());
  const double kp0 = rig.node().controller().config().gains[0].kp;
  rig.gain(0, host::Gain::kKp, static_cast<float>(0.5 * kp0), 60);
  EXPECT_EQ(reply(host::id::kGain, 60).result, RefusalReason::kAccepted);
  EXPECT_NEAR(rig.node().controller().config().gains[0].kp, 0.5 * kp0, 1e-6 * kp0);
  EXPECT_NEAR(rig.node().controller().config().gains[1].kp, kp0, 1e-12);
  rig.gain(0, host::Gain::kKp, static_cast<float>(2 * rig.config().gain_limits.kp_max[0]), 61);
  const HostReplyView big = reply(host::id::kGain, 61);
  EXPECT_EQ(big.result, RefusalReason::kOutOfRange);
  EXPECT_EQ(big.signal(), 3);  // "value"
  rig.gain(0, host::Gain::kKp, -1.0f, 62);
  EXPECT_EQ(reply(host::id::kGain, 62).result, RefusalReason::kOutOfRange);
  hal::CanFrame nan = rig.frame(host::id::kGain);
  rig.set(nan, "seq", 63);
  host::write_raw(nan, host::signal(host::id::kGain, "value"), 0x7FC00000u);
  rig.send(nan);  // a float NaN (write_physical would clamp it)
  EXPECT_EQ(reply(host::id::kGain, 63).result, RefusalReason::kMalformed);
  rig.gain(7, host::Gain::kKp, 0.1f, 64);
  EXPECT_EQ(reply(host::id::kGain, 64).result, RefusalReason::kOutOfRange);
  rig.gain(255, host::Gain::kFeedforward, 0.0f, 65);
  EXPECT_EQ(reply(host::id::kGain, 65).result, RefusalReason::kAccepted);
  EXPECT_FALSE(rig.node().controller().config().feedforward);
  rig.gain(255, host::Gain::kFeedforward, 0.5f, 66);
  EXPECT_EQ(reply(host::id::kGain, 66).result, RefusalReason::kOutOfRange);
  // While the drives are driven the core keeps its gains.
  rig.command(Command::kEnable, 67);
  EXPECT_EQ(reply(host::id::kCommand, 67).result, RefusalReason::kAccepted);
  ASSERT_TRUE(rig.run_until([&] { return rig.node().controller().mode() == Mode::kEnabled; }, 500));
  rig.gain(1, host::Gain::kKd, 0.0f, 68);
  EXPECT_EQ(reply(host::id::kGain, 68).result, RefusalReason::kWrongMode);
}

// A kp that cannot hold the joint is refused in every mode, before the mode matters: it would take
// effect at the next enable (model/gain_bounds.hpp's holding gain). Reads answer with the float32.
TEST_F(NodeTest, GainsBelowTheHoldingGainAreRefusedInEveryModeAndReadsAnswerTheValue) {
  ASSERT_TRUE(rig.start_up());
  const GainLimits& lim = rig.config().gain_limits;
  const double kp0 = rig.node().controller().config().gains[1].kp;
  auto read = [&](std::uint8_t axis, host::Gain g, host::GainReadOf what, std::uint8_t seq) {
    rig.send(host::gain_read_frame(axis, g, what, seq));
    const HostReplyView r = reply(host::id::kGain, seq);
    EXPECT_EQ(r.result, RefusalReason::kAccepted);
    return static_cast<double>(std::bit_cast<float>(r.detail));
  };
  EXPECT_EQ(read(1, host::Gain::kKp, host::GainReadOf::kInForce, 80),
            static_cast<double>(static_cast<float>(kp0)));
  EXPECT_EQ(read(1, host::Gain::kKp, host::GainReadOf::kLowerBound, 81),
            static_cast<double>(static_cast<float>(lim.kp_min[1])));
  EXPECT_EQ(read(1, host::Gain::kKp, host::GainReadOf::kUpperBound, 82),
            static_cast<double>(static_cast<float>(lim.kp_max[1])));
  EXPECT_EQ(read(0, host::Gain::kFeedforward, host::GainReadOf::kInForce, 83), 1.0);
  rig.send(host::gain_read_frame(255, host::Gain::kKp, host::GainReadOf::kInForce, 84));
  EXPECT_EQ(reply(host::id::kGain, 84).result,
            RefusalReason::kOutOfRange);  // a read names one axis
  // Ready: zero and just below the bound refused, the bound itself taken.
  rig.send(host::gain_frame(1, host::Gain::kKp, 0.0f, 85));
  const HostReplyView zero = reply(host::id::kGain, 85);
  EXPECT_EQ(zero.result, RefusalReason::kOutOfRange);
  EXPECT_EQ(zero.signal(), 3);  // "value"
  rig.send(host::gain_frame(255, host::Gain::kKp, static_cast<float>(0.99 * lim.kp_min[2]), 86));
  EXPECT_EQ(reply(host::id::kGain, 86).result, RefusalReason::kOutOfRange);
  EXPECT_EQ(rig.node().controller().config().gains[1].kp, kp0);
  rig.send(host::gain_frame(1, host::Gain::kKp, static_cast<float>(1.01 * lim.kp_min[1]), 87));
  EXPECT_EQ(reply(host::id::kGain, 87).result, RefusalReason::kAccepted);
  EXPECT_NEAR(rig.node().controller().config().gains[1].kp, 1.01 * lim.kp_min[1],
              1e-6 * lim.kp_min[1]);
  // Fault (the e-stop's hold): refused as well.
  rig.command(Command::kEnable, 90);
  EXPECT_EQ(reply(host::id::kCommand, 90).result, RefusalReason::kAccepted);
  ASSERT_TRUE(rig.run_until([&] { return rig.node().controller().mode() == Mode::kEnabled; }, 500));
  rig.command(Command::kEmergencyStop, 88);
  EXPECT_EQ(reply(host::id::kCommand, 88).result, RefusalReason::kAccepted);
  rig.run(5);
  ASSERT_EQ(rig.node().controller().mode(), Mode::kFault);
  rig.send(host::gain_frame(0, host::Gain::kKp, 0.0f, 89));
  EXPECT_EQ(reply(host::id::kGain, 89).result, RefusalReason::kOutOfRange);
}

// Frames that are not deliberate (host_frame_check.hpp) never reach the decoders: each is counted
// under its one reason and gets no answer; a repeated seq is answered; a deliberate frame with an
// unknown command is answered by the decoder.
TEST_F(NodeTest, FramesThatAreNotDeliberateAreCountedNotDecoded) {
  ASSERT_TRUE(rig.start_up());
  const host::GateCounters before = rig.node().host().gate().counters();
  hal::CanFrame f = host::command_frame(Command::kEnable, 70);
  f.len = 4;  // the check byte cut off
  rig.send_raw(f);
  hal::CanFrame bad = host::command_frame(Command::kEnable, 71);
  bad.data[3] ^= 0x10;  // one bit of the argument flipped
  rig.send_raw(bad);
  hal::CanFrame ext = host::command_frame(Command::kEnable, 72);
  ext.extended = true;
  rig.send_raw(ext);
  hal::CanFrame rtr = host::command_frame(Command::kEnable, 73);
  rtr.rtr = true;
  rig.send_raw(rtr);
  hal::CanFrame unknown = host::command_frame(Command::kEnable, 74);
  unknown.id = 0x6B0;
  rig.send_raw(unknown);
  hal::CanFrame piece = rig.frame(host::id::kTablePose);  // no upload open
  rig.send_raw(piece);
  rig.run(20);
  EXPECT_EQ(rig.node().controller().mode(), Mode::kReady) << "nothing of it enables";
  HostReplyView none;
  for (std::uint8_t seq = 70; seq <= 74; ++seq)
    EXPECT_FALSE(rig.await_reply(host::id::kCommand, seq, none, 0)) << int(seq);
  const host::GateCounters& c = rig.node().host().gate().counters();
  EXPECT_EQ(c.wrong_length - before.wrong_length, 1u);
  EXPECT_EQ(c.bad_check - before.bad_check, 1u);
  EXPECT_EQ(c.extended - before.extended, 1u);
  EXPECT_EQ(c.remote - before.remote, 1u);
  EXPECT_EQ(c.unknown_id - before.unknown_id, 1u);
  EXPECT_EQ(c.stray_pieces - before.stray_pieces, 1u);
  // The same deliberate frame twice: the second is a repeat, answered as such.
  rig.command(Command::kHold, 75);
  EXPECT_EQ(reply(host::id::kCommand, 75).result, RefusalReason::kWrongMode);
  rig.replies().clear();
  rig.command(Command::kHold, 75);
  EXPECT_EQ(reply(host::id::kCommand, 75).result, RefusalReason::kDuplicate);
  EXPECT_EQ(c.duplicate - before.duplicate, 1u);
  rig.command(static_cast<Command>(99), 76);
  const HostReplyView u = reply(host::id::kCommand, 76);
  EXPECT_EQ(u.result, RefusalReason::kUnknownCommand);
  EXPECT_EQ(u.signal(), 1);
  // StatusLink and StatusRefusals carry the counters and the wire map version.
  rig.host_rx().clear();
  rig.run(60);
  bool link = false, refusals = false;
  for (const hal::CanFrame& s : rig.host_rx()) {
    if (s.id == host::id::kStatusLink) {
      link = true;
      EXPECT_EQ(s.data[0], host::kWireMapVersion);
      EXPECT_EQ(s.data[1], 76);  // the last seq admitted
      EXPECT_EQ(host::read_raw(s, host::signal(host::id::kStatusLink, "bad_check")), c.bad_check);
      EXPECT_EQ(host::read_raw(s, host::signal(host::id::kStatusLink, "duplicate_seq")),
                c.duplicate);
      EXPECT_EQ(host::read_raw(s, host::signal(host::id::kStatusLink, "wrong_dlc")),
                c.wrong_length);
    }
    if (s.id == host::id::kStatusRefusals) {
      refusals = true;
      EXPECT_EQ(host::read_raw(s, host::signal(host::id::kStatusRefusals, "unknown_id")),
                c.unknown_id);
      EXPECT_EQ(host::read_raw(s, host::signal(host::id::kStatusRefusals, "remote")), c.remote);
      EXPECT_EQ(host::read_raw(s, host::signal(host::id::kStatusRefusals, "extended")), c.extended);
      EXPECT_EQ(host::read_raw(s, host::signal(host::id::kStatusRefusals, "stray_pieces")),
                c.stray_pieces);
    }
  }
  EXPECT_TRUE(link && refusals);
}

// One host frame per period at most, and none in a period that carries a heartbeat or a
// statusword TPDO sent by its event timer (event_traffic.hpp): 565 + 135 = 700 bit times, 70.0 %
// of 1 ms at 1 Mbit/s (bus_load.hpp), is the most any period holds besides those frames.
TEST_F(NodeTest, StatusFramesFitTheBusBudget) {
  ASSERT_TRUE(rig.start_up());
  rig.run(300);  // the drives' event timers and heartbeats seen at least twice
  rig.host_rx().clear();
  rig.bus_rx().clear();
  const int n = 600;
  rig.run(n);
  std::array<int, 16> count{};
  for (const hal::CanFrame& f : rig.host_rx()) {
    ASSERT_GE(f.id, host::id::kReply);
    ++count[f.id - host::id::kReply];
  }
  const auto [lo, hi] = std::minmax_element(count.begin() + 1, count.begin() + 6);
  // The sixth slot: StatusLink, StatusRefusals and StatusDrives in turn.
  const int link = count[host::id::kStatusLink - host::id::kReply];
  const int refusals = count[host::id::kStatusRefusals - host::id::kReply];
  const int drives = count[host::id::kStatusDrives - host::id::kReply];
  EXPECT_NEAR(link, refusals, 1);
  EXPECT_NEAR(link, drives, 1);
  EXPECT_LE(link, n / (kSixthSlotMessages * kStatusSlots) + 1);
  EXPECT_GE(link, n / (2 * kSixthSlotMessages * kStatusSlots)) << "each at least every 36 periods";
  EXPECT_LE(*hi, n / kStatusSlots + 1);  // 1000/6 Hz each at most
  EXPECT_LE(*hi - *lo, 1) << "the status messages take turns";
  // Quiet periods: the controller's heartbeat every 5 ms and each drive's every 10 ms take a period
  // each, so a status message comes about every 12 periods (49 in 600, measured).
  EXPECT_GE(*lo, n / 13) << "each at least every 13 periods";
  EXPECT_LE(rig.host_rx().size(), static_cast<std::size_t>(n));  // at most one frame per cycle

  std::map<std::int64_t, std::pair<int, int>> per_period;  // host frames, heartbeats + event TPDOs
  for (const hal::CanFrame& f : rig.bus_rx()) {
    auto& p = per_period[f.timestamp / NodeRig::kPeriod];
    if (f.id >= host::id::kReply && f.id <= host::id::kStatusRefusals) ++p.first;
    if ((f.id > 0x700 && f.id <= 0x77F) || (f.id >= 0x281 && f.id <= 0x283)) ++p.second;
  }
  int event_periods = 0, shared = 0;
  for (const auto& [k, p] : per_period) {
    EXPECT_LE(p.first, 1) << "period " << k;
    if (p.second > 0) ++event_periods;
    if (p.second > 0 && p.first > 0) ++shared;
  }
  EXPECT_GE(event_periods, n / 10) << "heartbeats every 10 ms (the rig's drives power up together)";
  EXPECT_EQ(shared, 0);
  EXPECT_GE(rig.node().host().counters().periods_yielded,
            static_cast<std::uint64_t>(event_periods));
  EXPECT_NEAR(rig.node().bus_load().worst_pct, 56.5, 1e-9);
  EXPECT_NEAR(rig.node().bus_load().with_host_pct, 70.0, 1e-9);
}

// NodeConfig's period and bit rate are their one source: the control core runs at that period
// (nobody sets controller.period by hand) and the bus-load figures and their line use both.
TEST(ControllerNodeConfig, PeriodAndBitrateComeFromTheNodeConfig) {
  hal::ManualClock clock;
  hal::VirtualBus bus(clock, hal::VirtualBusConfig{});
  NodeConfig cfg = make_node_config(bare_motor_parameters());
  cfg.period = 2'000'000;
  cfg.bitrate = 500'000;
  ASSERT_EQ(cfg.controller.period, 1'000'000);
  auto ep = bus.open_endpoint();
  const auto node = std::make_unique<ControllerNode>(*ep, clock, cfg);
  EXPECT_EQ(node->controller().config().period, 2'000'000);
  EXPECT_EQ(node->config().controller.period, 2'000'000);
  EXPECT_DOUBLE_EQ(node->bus_load().period_bits, 1000.0);  // 2 ms at 500 kbit/s
  EXPECT_DOUBLE_EQ(node->bus_load().worst_pct, 56.5);
  std::array<char, 256> buf{};
  const std::string line(buf.data(), node->describe_bus_load(buf));
  EXPECT_NE(line.find("3 drives, 2000 us period, 500000 bit/s: cyclic worst case 565 bits"),
            std::string::npos)
      << line;
}

TEST_F(NodeTest, ShutdownDisablesTheDrivesThenStopsThePdos) {
  bring_up();
  rig.node().request_shutdown(rig.clock().now());
  ASSERT_TRUE(rig.run_until([&] { return rig.node().shutdown_done(); }, 100));
  EXPECT_TRUE(rig.node().shutdown_confirmed());
  rig.run(5);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(rig.drive(i).state(), State::kSwitchOnDisabled) << i;
    EXPECT_EQ(rig.drive(i).nmt_state(), canopen::NmtState::kPreOperational) << i;
  }
}

TEST_F(NodeTest, TelemetryRingFillsEveryCycle) {
  ASSERT_TRUE(rig.start_up());
  auto& ring = rig.node().telemetry();
  control::TelemetryRecord<double> rec;
  while (ring.pop(rec)) {
  }
  rig.run(10);
  int n = 0;
  std::uint64_t last = 0;
  while (ring.pop(rec)) {
    if (n > 0) {
      EXPECT_EQ(rec.cycle, last + 1);
    }
    last = rec.cycle;
    ++n;
  }
  EXPECT_EQ(n, 10);
}

}  // namespace
}  // namespace hip::app::test
