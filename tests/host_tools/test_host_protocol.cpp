// tests/host_tools/test_host_protocol.cpp: the host protocol's one source of truth holds
// together: the committed DBC is exactly what `hipctl dbc` generates from the table, identifiers
// stay clear of every CiA 301 COB-ID of nodes 1..127, layouts fit their frames without overlap,
// and the codec round-trips physical values (with clamping at the ranges); the check byte is
// CRC-8/AUTOSAR and the gate counts every refusal once (host_frame_check.hpp); the wire's command
// numbers and jog identifiers map to the control core's vocabulary and back (host_command_map.hpp).
#include <gtest/gtest.h>

#include <set>

#include "firmware/app/host_command_map.hpp"
#include "firmware/app/host_frame_check.hpp"
#include "firmware/app/host_protocol.hpp"
#include "tests/host_tools/run_command.hpp"

namespace {

using namespace hip::app::host;

TEST(HostProtocol, CommittedDbcIsGeneratedFromTheTable) {
  const auto r = hip::test::run_command(std::string(HIPCTL_PATH) + " dbc");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string committed =
      hip::test::slurp(std::string(HIP_SOURCE_DIR) + "/host_tools/dbc/hipjoint.dbc");
  EXPECT_EQ(r.out, committed) << "regenerate with: hipctl dbc > host_tools/dbc/hipjoint.dbc";
}

TEST(HostProtocol, IdentifiersCollideWithNoCanopenCobId) {
  std::set<std::uint32_t> canopen = {0x000, 0x080};
  for (std::uint32_t node = 1; node <= 127; ++node) {
    for (std::uint32_t base : {0x080u, 0x180u, 0x200u, 0x280u, 0x300u, 0x380u, 0x400u, 0x480u,
                               0x500u, 0x580u, 0x600u, 0x700u}) {
      canopen.insert(base + node);
    }
  }
  std::set<std::uint32_t> seen;
  for (const Message& m : kMessages) {
    EXPECT_EQ(canopen.count(m.id), 0u) << m.name;
    EXPECT_TRUE(seen.insert(m.id).second) << "duplicate id " << m.id;
    EXPECT_LE(m.id, 0x7FFu);
  }
}

TEST(HostProtocol, SignalsFitTheirFrameWithoutOverlap) {
  for (const Message& m : kMessages) {
    ASSERT_LE(m.length, 8);
    unsigned used = 0;
    for (const Signal& s : m.signals) {
      ASSERT_TRUE(s.bits == 8 || s.bits == 16 || s.bits == 32) << m.name << "." << s.name;
      ASSERT_LE(s.start_byte + s.bits / 8, m.length) << m.name << "." << s.name;
      const unsigned mask = ((1u << (s.bits / 8)) - 1u) << s.start_byte;
      EXPECT_EQ(used & mask, 0u) << m.name << "." << s.name << " overlaps";
      used |= mask;
      if (s.is_float) {
        EXPECT_EQ(s.bits, 32);
      }
    }
  }
}

TEST(HostProtocol, CodecRoundTripsAndClamps) {
  const Message& pose = *find_message(id::kStatusPose);
  auto f = make_frame(pose);
  write_physical(f, *find_signal(pose, "alpha"), -0.12351);  // nearest step: -1235
  write_physical(f, *find_signal(pose, "beta"), 3.0);
  write_physical(f, *find_signal(pose, "gamma"), 99.0);  // clamps to +3.2767
  write_physical(f, *find_signal(pose, "tracking_error"), 0.00123);
  EXPECT_NEAR(read_physical(f, *find_signal(pose, "alpha")), -0.1235, 1e-12);
  EXPECT_NEAR(read_physical(f, *find_signal(pose, "beta")), 3.0, 1e-12);
  EXPECT_NEAR(read_physical(f, *find_signal(pose, "gamma")), 3.2767, 1e-12);
  EXPECT_NEAR(read_physical(f, *find_signal(pose, "tracking_error")), 0.00123, 1e-12);
  // Little-endian: alpha = -1235 counts = 0xFB2D.
  EXPECT_EQ(f.data[0], 0x2D);
  EXPECT_EQ(f.data[1], 0xFB);

  const Message& gain = *find_message(id::kGain);
  auto g = make_frame(gain);
  write_physical(g, *find_signal(gain, "value"), 12.5);
  EXPECT_EQ(read_physical(g, *find_signal(gain, "value")), 12.5);
  EXPECT_EQ(g.len, 8);
}

// CRC-8/AUTOSAR's catalogue check value, and the check byte over identifier and payload.
TEST(HostProtocol, CheckByteIsCrc8AutosarOverIdentifierAndPayload) {
  const std::uint8_t digits[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_EQ(crc8_update(0xFF, digits, sizeof digits) ^ 0xFF, 0xDF);
  hip::hal::CanFrame f = command_frame(Command::kEnable, 7);
  ASSERT_EQ(f.len, 5);
  const std::uint8_t bytes[] = {0x80, 0x06, 1, 7, 0, 0};
  EXPECT_EQ(f.data[4], crc8_update(0xFF, bytes, sizeof bytes) ^ 0xFF);
  // The same payload under another identifier has another check byte.
  EXPECT_NE(frame_check(id::kCommand, f.data.data(), 4), frame_check(id::kMove, f.data.data(), 4));
  // Every host->controller message but the upload pieces has seq and check, check in its last byte.
  for (const Message& m : kMessages) {
    if (m.sender != Node::kHost) continue;
    const bool piece = m.id == id::kTableTime || m.id == id::kTablePose || m.id == id::kParamData;
    const Signal* c = check_signal(m);
    EXPECT_EQ(c == nullptr, piece) << m.name;
    EXPECT_EQ(find_signal(m, "seq") == nullptr, piece) << m.name;
    if (c) {
      EXPECT_EQ(c->start_byte, m.length - 1) << m.name;
    }
  }
}

// The gate counts each refusal under its one reason and remembers the seq per identifier.
TEST(HostProtocol, GateRefusesAndCountsEachReasonOnce) {
  HostFrameGate g;
  hip::hal::CanFrame f = command_frame(Command::kHold, 3);
  EXPECT_EQ(g.admit(f), Admission::kAdmitted);
  EXPECT_EQ(g.admit(f), Admission::kDuplicate);  // the same frame again
  hip::hal::CanFrame estop = command_frame(Command::kEmergencyStop, 3);
  EXPECT_EQ(g.admit(estop), Admission::kAdmitted);
  EXPECT_EQ(g.admit(estop), Admission::kAdmitted);  // an e-stop is always taken
  hip::hal::CanFrame bad = command_frame(Command::kHold, 4);
  bad.data[2] ^= 1;
  EXPECT_EQ(g.admit(bad), Admission::kBadCheck);
  hip::hal::CanFrame shortf = command_frame(Command::kHold, 5);
  shortf.len = 4;
  EXPECT_EQ(g.admit(shortf), Admission::kWrongLength);
  hip::hal::CanFrame unknown = command_frame(Command::kHold, 6);
  unknown.id = 0x690;
  EXPECT_EQ(g.admit(unknown), Admission::kUnknownId);
  unknown.id = id::kStatusMode;  // a controller's identifier sent by someone else
  EXPECT_EQ(g.admit(unknown), Admission::kUnknownId);
  hip::hal::CanFrame ext = command_frame(Command::kHold, 7);
  ext.extended = true;
  EXPECT_EQ(g.admit(ext), Admission::kExtended);
  hip::hal::CanFrame rtr = command_frame(Command::kHold, 8);
  rtr.rtr = true;
  EXPECT_EQ(g.admit(rtr), Admission::kRemote);
  const GateCounters& c = g.counters();
  EXPECT_EQ(c.admitted, 3u);
  EXPECT_EQ(c.duplicate, 1u);
  EXPECT_EQ(c.bad_check, 1u);
  EXPECT_EQ(c.wrong_length, 1u);
  EXPECT_EQ(c.unknown_id, 2u);
  EXPECT_EQ(c.extended, 1u);
  EXPECT_EQ(c.remote, 1u);
  EXPECT_EQ(g.last_seq(), 3);
}

// Every controller command that has a HostCommand frame decodes back to itself; the others (move,
// jog, none) have none, and the wire commands the host server acts on itself carry no controller
// command. The numbers outside the table are unknown.
TEST(HostProtocol, CommandMapRoundTrips) {
  using hip::control::CommandType;
  int in_frame = 0;
  for (int t = 0; t <= static_cast<int>(CommandType::kHome); ++t) {
    const auto type = static_cast<CommandType>(t);
    const CommandOnWire w = command_on_wire(type);
    const bool own_message =
        type == CommandType::kNone || type == CommandType::kMoveTo || type == CommandType::kJog;
    EXPECT_EQ(w.in_command_frame, !own_message) << hip::control::command_name(type);
    if (!w.in_command_frame) continue;
    ++in_frame;
    EXPECT_TRUE(known_command(static_cast<std::uint8_t>(w.command)));
    EXPECT_EQ(command_of(w.command, w.arg), type) << hip::control::command_name(type);
  }
  EXPECT_EQ(in_frame, 8);
  EXPECT_EQ(command_of(Command::kRunTrajectory, 2), CommandType::kNone);
  for (Command c :
       {Command::kTableBegin, Command::kTableFinish, Command::kMoveDuration, Command::kStep})
    EXPECT_EQ(command_of(c, 5), CommandType::kNone) << command_name(c);
  int known = 0;
  for (int v = 0; v < 256; ++v) known += known_command(static_cast<std::uint8_t>(v)) ? 1 : 0;
  EXPECT_EQ(known, static_cast<int>(Command::kStep));  // 1..11, no gaps
  EXPECT_FALSE(known_command(0));
}

TEST(HostProtocol, JogFrameIsTheIdentifier) {
  using hip::control::JogFrame;
  EXPECT_EQ(jog_id(JogFrame::kMotor), id::kJog);
  EXPECT_EQ(jog_id(JogFrame::kPlatform), id::kJogAxis);
  for (JogFrame f : {JogFrame::kMotor, JogFrame::kPlatform}) EXPECT_EQ(jog_frame_of(jog_id(f)), f);
}

}  // namespace
