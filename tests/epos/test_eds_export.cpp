// tests/epos/test_eds_export.cpp: the EDS is generated from the drive's own table: every entry
// appears with its type, access, mapping flag and default; the Python check (check_eds.py, run as
// its own ctest) parses the written file like a CANopen tool.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <string>

#include "sim/epos/eds_writer.hpp"
#include "sim/epos/object_dictionary.hpp"

namespace hip::sim::epos {
namespace {

std::string section_of(const std::string& eds, const std::string& name) {
  const auto at = eds.find("[" + name + "]\n");
  if (at == std::string::npos) return {};
  const auto end = eds.find("\n\n", at);
  return eds.substr(at, end - at);
}

TEST(EposEds, EveryEntryIsDescribed) {
  const std::string eds = write_eds();
  for (const Entry& e : epos4_entries()) {
    const std::string name = e.kind == ObjectKind::kVar
                                 ? fmt::format("{:04X}", e.index)
                                 : fmt::format("{:04X}sub{:X}", e.index, e.sub);
    const std::string s = section_of(eds, name);
    ASSERT_FALSE(s.empty()) << name;
    EXPECT_NE(s.find(fmt::format("DataType=0x{:04X}", static_cast<unsigned>(e.type))),
              std::string::npos)
        << name;
    EXPECT_NE(s.find(fmt::format("PDOMapping={}", e.pdo_mappable ? 1 : 0)), std::string::npos)
        << name;
  }
  EXPECT_NE(section_of(eds, "1800sub1").find("DefaultValue=$NODEID+0x40000180"), std::string::npos);
  EXPECT_NE(section_of(eds, "6041").find("AccessType=ro"), std::string::npos);
  EXPECT_NE(section_of(eds, "6040").find("AccessType=rw"), std::string::npos);
  EXPECT_NE(section_of(eds, "1005").find("AccessType=const"), std::string::npos);
  EXPECT_NE(section_of(eds, "605A").find("LowLimit=0\nHighLimit=8"), std::string::npos);
  EXPECT_TRUE(section_of(eds, "1006").empty());
  // The modes: 6502 advertises PP, PV, homing, CSP, CSV, CST, the same set 6060 accepts
  // (test_profile_modes.cpp); the power-up mode 1 is among them.
  EXPECT_NE(section_of(eds, "6502").find("DefaultValue=0x3A5\n"), std::string::npos);
  EXPECT_NE(section_of(eds, "6060").find("DefaultValue=1\n"), std::string::npos);
  EXPECT_NE(section_of(eds, "6061").find("DefaultValue=1\n"), std::string::npos);
  for (const char* pp_pv :
       {"6081", "6083", "6084", "6086", "607F", "6067", "6068", "606D", "606E"}) {
    EXPECT_NE(section_of(eds, pp_pv).find("AccessType=rw"), std::string::npos) << pp_pv;
  }
  for (const char* homing : {"6098", "6099sub1", "6099sub2", "609A", "607C", "30B1", "30B2"}) {
    EXPECT_NE(section_of(eds, homing).find("AccessType=rw"), std::string::npos) << homing;
  }
}

}  // namespace
}  // namespace hip::sim::epos
