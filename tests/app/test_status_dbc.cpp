// tests/app/test_status_dbc.cpp: the status frames the node sends decode with the committed DBC
// file (host_tools/dbc/hipjoint.dbc) to the values the node reported: what a cantools or SavvyCAN
// user sees is what the firmware meant. The DBC is parsed here independently of the C++ table.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>

#include "tests/app/node_rig.hpp"

namespace hip::app::test {
namespace {

struct DbcSignal {
  int start = 0, length = 0;
  bool is_signed = false;
  double scale = 1, offset = 0;
};
using DbcMessages = std::map<std::uint32_t, std::map<std::string, DbcSignal>>;

DbcMessages parse_dbc(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  DbcMessages out;
  const std::regex bo(R"(^BO_ (\d+) \w+: \d+ \w+)");
  const std::regex sg(R"(^ SG_ (\w+) : (\d+)\|(\d+)@1([+-]) \(([^,]+),([^)]+)\))");
  std::uint32_t current = 0;
  std::string line;
  std::smatch m;
  while (std::getline(in, line)) {
    if (std::regex_search(line, m, bo)) {
      current = static_cast<std::uint32_t>(std::stoul(m[1]));
    } else if (std::regex_search(line, m, sg)) {
      DbcSignal s;
      s.start = std::stoi(m[2]);
      s.length = std::stoi(m[3]);
      s.is_signed = m[4] == "-";
      s.scale = std::stod(m[5]);
      s.offset = std::stod(m[6]);
      out[current][m[1]] = s;
    }
  }
  return out;
}

double decode(const hal::CanFrame& f, const DbcSignal& s) {
  std::uint64_t raw = 0;
  for (int b = 0; b < 8; ++b) raw |= std::uint64_t{f.data[static_cast<std::size_t>(b)]} << (8 * b);
  raw = (raw >> s.start) & ((std::uint64_t{1} << s.length) - 1);
  double v = static_cast<double>(raw);
  if (s.is_signed && (raw >> (s.length - 1)) != 0) v -= std::ldexp(1.0, s.length);
  return v * s.scale + s.offset;
}

TEST(AppStatusDbc, StatusFramesDecodeWithTheCommittedDbc) {
  const DbcMessages dbc = parse_dbc(std::string(HIP_SOURCE_DIR) + "/host_tools/dbc/hipjoint.dbc");
  ASSERT_EQ(dbc.size(), host::kMessages.size());
  NodeRig rig;
  ASSERT_TRUE(rig.start_up()) << canopen::master_phase_name(rig.node().master().phase()) << " "
                              << rig.node().master().error().name() << " drive "
                              << int(rig.node().master().error().drive) << " "
                              << rig.node().master().error().config.what() << " mode "
                              << control::mode_name(rig.node().controller().mode());
  rig.command(host::Command::kEnable, 1);
  ASSERT_TRUE(rig.run_until(
      [&] { return rig.node().controller().mode() == control::Mode::kEnabled; }, 500));
  rig.jog(control::JogFrame::kPlatform, 0.2, -0.1, 0.05, 2);  // something non-zero to report
  std::map<std::uint32_t, int> seen;
  for (int k = 0; k < 240; ++k) {  // status messages every 6 to 13 periods (host_server.hpp)
    if (k % 20 == 0)
      rig.jog(control::JogFrame::kPlatform, 0.2, -0.1, 0.05, static_cast<std::uint8_t>(3 + k));
    rig.host_rx().clear();
    rig.cycle();
    const StatusSnapshot& s = rig.node().status();  // what the node sent this cycle
    for (const hal::CanFrame& f : rig.host_rx()) {
      if (f.id == host::id::kReply) continue;
      ASSERT_TRUE(dbc.count(f.id)) << f.id;
      const auto& sig = dbc.at(f.id);
      ++seen[f.id];
      switch (f.id) {
        case host::id::kStatusMode:
          EXPECT_EQ(decode(f, sig.at("mode")), static_cast<double>(s.mode));
          EXPECT_EQ(decode(f, sig.at("drive_flags")), 7.0);  // all three enabled, none faulted
          EXPECT_EQ(decode(f, sig.at("fault_count")), 0.0);
          EXPECT_EQ(decode(f, sig.at("cycle")), static_cast<double>(s.cycle & 0xFFFF));
          break;
        case host::id::kStatusPose:
          EXPECT_NEAR(decode(f, sig.at("alpha")), s.q[0], 0.6e-4);
          EXPECT_NEAR(decode(f, sig.at("beta")), s.q[1], 0.6e-4);
          EXPECT_NEAR(decode(f, sig.at("gamma")), s.q[2], 0.6e-4);
          EXPECT_NEAR(decode(f, sig.at("tracking_error")), s.tracking_error(), 0.6e-5);
          break;
        case host::id::kStatusTheta:
          for (int i = 0; i < 3; ++i)
            EXPECT_NEAR(decode(f, sig.at("theta" + std::to_string(i + 1))),
                        s.theta[static_cast<std::size_t>(i)], 0.6e-4);
          EXPECT_NEAR(decode(f, sig.at("progress")), s.progress, 0.6e-3);
          break;
        case host::id::kStatusTorque:
          for (int i = 0; i < 3; ++i)
            EXPECT_NEAR(decode(f, sig.at("torque" + std::to_string(i + 1))),
                        s.torque[static_cast<std::size_t>(i)], 0.6e-4);
          EXPECT_NEAR(decode(f, sig.at("bus_load")), 70.0, 0.051);
          break;
        case host::id::kStatusTiming:
          EXPECT_NEAR(decode(f, sig.at("deadline_misses")), s.deadline_misses, 0.0);
          EXPECT_NEAR(decode(f, sig.at("compute_max")), s.compute_max, 0.6e-6);
          break;
        case host::id::kStatusLink: {
          const host::GateCounters& c = rig.node().host().gate().counters();
          EXPECT_EQ(decode(f, sig.at("wire_map_version")),
                    static_cast<double>(host::kWireMapVersion));
          EXPECT_EQ(decode(f, sig.at("last_seq")),
                    static_cast<double>(rig.node().host().gate().last_seq()));
          EXPECT_EQ(decode(f, sig.at("bad_check")), static_cast<double>(c.bad_check));
          EXPECT_EQ(decode(f, sig.at("duplicate_seq")), static_cast<double>(c.duplicate));
          EXPECT_EQ(decode(f, sig.at("wrong_dlc")), static_cast<double>(c.wrong_length));
          break;
        }
        case host::id::kStatusRefusals: {
          const host::GateCounters& c = rig.node().host().gate().counters();
          EXPECT_EQ(decode(f, sig.at("unknown_id")), static_cast<double>(c.unknown_id));
          EXPECT_EQ(decode(f, sig.at("remote")), static_cast<double>(c.remote));
          EXPECT_EQ(decode(f, sig.at("extended")), static_cast<double>(c.extended));
          EXPECT_EQ(decode(f, sig.at("stray_pieces")), static_cast<double>(c.stray_pieces));
          break;
        }
        case host::id::kStatusDrives:
          for (int i = 0; i < 3; ++i)
            EXPECT_EQ(decode(f, sig.at("drive" + std::to_string(i + 1))),
                      static_cast<double>(control::DriveStatus::kEnabled));  // heard, enabled
          EXPECT_EQ(decode(f, sig.at("recovery")), 0.0);
          EXPECT_EQ(decode(f, sig.at("singularity")), static_cast<double>(s.singularity));
          EXPECT_NEAR(decode(f, sig.at("singularity_margin")), s.singularity_margin, 0.6e-4);
          EXPECT_EQ(decode(f, sig.at("unpowered_motion")), 0.0);
          break;
        default:
          ADD_FAILURE() << "unexpected id " << f.id;
      }
    }
  }
  for (std::uint32_t id = host::id::kStatusMode; id <= host::id::kStatusTiming; ++id)
    EXPECT_GE(seen[id], 240 / 13) << id;
  // The sixth slot's three messages take turns.
  EXPECT_GE(seen[host::id::kStatusLink], 4);
  EXPECT_GE(seen[host::id::kStatusRefusals], 4);
  EXPECT_GE(seen[host::id::kStatusDrives], 4);
  EXPECT_GT(std::abs(rig.node().status().q[0]), 0.01) << "the jog moved the platform";
}

}  // namespace
}  // namespace hip::app::test
