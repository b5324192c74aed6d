// host_tools/hipctl/drive_parameter_set.cpp: see drive_parameter_set.hpp. Types are the EPOS4's
// (maxon firmware specification, as the emulator's sim/epos/od_table.cpp has them).
#include "host_tools/hipctl/drive_parameter_set.hpp"

#include <deque>
#include <string>

namespace hip::tools {

namespace {

std::vector<DriveParameter> build() {
  using canopen::ObjectAddress;
  using T = SdoType;
  std::vector<DriveParameter> p = {
      {{0x6060, 0}, T::kI8, "modes of operation", ParamGroup::kPlain},
      {{0x60C2, 1}, T::kU8, "interpolation time period value", ParamGroup::kPlain},
      {{0x60C2, 2}, T::kI8, "interpolation time index", ParamGroup::kPlain},
      {{0x1017, 0}, T::kU16, "producer heartbeat time (ms)", ParamGroup::kPlain},
      {{0x1016, 1}, T::kU32, "consumer heartbeat 1 (node << 16 | ms)", ParamGroup::kPlain},
      {{0x1016, 2}, T::kU32, "consumer heartbeat 2 (node << 16 | ms)", ParamGroup::kPlain},
      {{0x6007, 0}, T::kI16, "abort connection option code", ParamGroup::kPlain},
      {{0x605A, 0}, T::kI16, "quick stop option code", ParamGroup::kPlain},
      {{0x605B, 0}, T::kI16, "shutdown option code", ParamGroup::kPlain},
      {{0x605C, 0}, T::kI16, "disable operation option code", ParamGroup::kPlain},
      {{0x605E, 0}, T::kI16, "fault reaction option code", ParamGroup::kPlain},
      {{0x6402, 0}, T::kU16, "motor type", ParamGroup::kPlain},
      {{0x3000, 1}, T::kU32, "sensors configuration", ParamGroup::kPlain},
      {{0x3000, 4},
       T::kU32,
       "axis configuration miscellaneous (bit 0 polarity)",
       ParamGroup::kPlain},
      {{0x3001, 1}, T::kU32, "nominal current (mA)", ParamGroup::kPlain},
      {{0x3001, 2}, T::kU32, "output current limit (mA)", ParamGroup::kPlain},
      {{0x3001, 3}, T::kU8, "number of pole pairs", ParamGroup::kPlain},
      {{0x3001, 4}, T::kU16, "thermal time constant winding (0.1 s)", ParamGroup::kPlain},
      {{0x3001, 5}, T::kU32, "torque constant (uNm/A)", ParamGroup::kPlain},
      {{0x3002, 1}, T::kU32, "motor resistance (mOhm)", ParamGroup::kPlain},
      {{0x3002, 2}, T::kU16, "motor inductance (uH)", ParamGroup::kPlain},
      {{0x3003, 1}, T::kU32, "gear reduction numerator", ParamGroup::kPlain},
      {{0x3003, 2}, T::kU32, "gear reduction denominator", ParamGroup::kPlain},
      {{0x3003, 3}, T::kU32, "max gear input speed (rpm)", ParamGroup::kPlain},
      {{0x3010, 1}, T::kU32, "encoder pulses per turn", ParamGroup::kPlain},
      {{0x3010, 2}, T::kU16, "encoder type", ParamGroup::kPlain},
      {{0x30A0, 1}, T::kU32, "current controller P gain (uV/A)", ParamGroup::kPlain},
      {{0x30A0, 2}, T::kU32, "current controller I gain (uV/(A ms))", ParamGroup::kPlain},
      {{0x6065, 0}, T::kU32, "following error window (counts)", ParamGroup::kPlain},
      {{0x6080, 0}, T::kU32, "max motor speed (rpm)", ParamGroup::kPlain},
      {{0x607F, 0}, T::kU32, "max profile velocity (rpm)", ParamGroup::kPlain},
      {{0x6081, 0}, T::kU32, "profile velocity (rpm)", ParamGroup::kPlain},
      {{0x6083, 0}, T::kU32, "profile acceleration (rpm/s)", ParamGroup::kPlain},
      {{0x6084, 0}, T::kU32, "profile deceleration (rpm/s)", ParamGroup::kPlain},
      {{0x6086, 0}, T::kI16, "motion profile type", ParamGroup::kPlain},
      {{0x6067, 0}, T::kU32, "position window (counts)", ParamGroup::kPlain},
      {{0x6068, 0}, T::kU16, "position window time (ms)", ParamGroup::kPlain},
      {{0x606D, 0}, T::kU16, "velocity window (rpm)", ParamGroup::kPlain},
      {{0x606E, 0}, T::kU16, "velocity window time (ms)", ParamGroup::kPlain},
      {{0x6085, 0}, T::kU32, "quick stop deceleration (rpm/s)", ParamGroup::kPlain},
      {{0x6076, 0}, T::kU32, "motor rated torque (uNm)", ParamGroup::kDerived},
  };
  for (int rx = 1; rx >= 0; --rx) {
    const char* dir = rx ? "RPDO" : "TPDO";
    const std::uint16_t comm = rx ? 0x1400 : 0x1800;
    const std::uint16_t map = rx ? 0x1600 : 0x1A00;
    for (std::uint16_t n = 0; n < 4; ++n) {
      // Names live as long as the static list: a deque never moves its strings.
      static std::deque<std::string> names;
      auto name = [&](const std::string& s) -> std::string_view { return names.emplace_back(s); };
      const std::string pdo = std::string(dir) + std::to_string(n + 1);
      p.push_back({{static_cast<std::uint16_t>(comm + n), 1},
                   T::kU32,
                   name(pdo + " COB-ID"),
                   ParamGroup::kPdoComm});
      p.push_back({{static_cast<std::uint16_t>(comm + n), 2},
                   T::kU8,
                   name(pdo + " transmission type"),
                   ParamGroup::kPdoComm});
      if (!rx) {
        p.push_back({{static_cast<std::uint16_t>(comm + n), 3},
                     T::kU16,
                     name(pdo + " inhibit time (100 us)"),
                     ParamGroup::kPdoComm});
        p.push_back({{static_cast<std::uint16_t>(comm + n), 5},
                     T::kU16,
                     name(pdo + " event timer (ms)"),
                     ParamGroup::kPdoComm});
      }
      p.push_back({{static_cast<std::uint16_t>(map + n), 0},
                   T::kU8,
                   name(pdo + " number of mapped objects"),
                   ParamGroup::kPdoMapping});
      for (std::uint8_t i = 1; i <= 8; ++i) {
        p.push_back({{static_cast<std::uint16_t>(map + n), i},
                     T::kU32,
                     name(pdo + " mapped object " + std::to_string(i)),
                     ParamGroup::kPdoMapping});
      }
    }
  }
  return p;
}

}  // namespace

const std::vector<DriveParameter>& drive_parameter_set() {
  static const std::vector<DriveParameter> set = build();
  return set;
}

}  // namespace hip::tools
