// tests/host_tools/test_host_protocol.cpp: the host protocol's one source of truth holds
// together: the committed DBC is exactly what `hipctl dbc` generates from the table, identifiers
// stay clear of every CiA 301 COB-ID of nodes 1..127, layouts fit their frames without overlap,
// and the codec round-trips physical values (with clamping at the ranges).
#include <gtest/gtest.h>

#include <set>

#include "firmware/app/host_protocol.hpp"
#include "tests/host_tools/run_command.hpp"

namespace {

using namespace hip::app::host;

TEST(HostProtocol, CommittedDbcIsGeneratedFromTheTable) {
  const auto r = hip::test::run_command(std::string(HIPCTL_PATH) + " dbc");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string committed = hip::test::slurp(std::string(HIP_SOURCE_DIR) + "/host_tools/dbc/hipjoint.dbc");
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
  EXPECT_EQ(g.len, 7);
}

}  // namespace
