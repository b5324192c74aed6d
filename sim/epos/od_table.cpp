// sim/epos/od_table.cpp: the EPOS4 object dictionary subset this emulator implements, with the
// EPOS4 defaults (maxon EPOS4 Firmware Specification; a maxon EPOS4 EDS, Module 50/5, firmware
// 0x0150). Values marked "unverified" come from one source only and are kept as named constants.
// Ranges not given by the sources are the data type's range.
#include <algorithm>
#include <array>
#include <limits>

#include "sim/epos/object_dictionary.hpp"

namespace hip::sim::epos {
namespace {

constexpr std::int64_t kU8Max = 0xFF;
constexpr std::int64_t kU16Max = 0xFFFF;
constexpr std::int64_t kU32Max = 0xFFFFFFFF;
constexpr std::int64_t kI8Min = -128, kI8Max = 127;
constexpr std::int64_t kI16Min = -32768, kI16Max = 32767;
constexpr std::int64_t kI32Min = std::numeric_limits<std::int32_t>::min();
constexpr std::int64_t kI32Max = std::numeric_limits<std::int32_t>::max();

// CiA 402 device type: profile 402, additional information "servo drive".
constexpr std::int64_t kDeviceType = canopen::kDeviceTypeCia402Servo;
constexpr std::int64_t kMaxonVendorId = canopen::kMaxonVendorId;
constexpr std::int64_t kEpos4ProductCode = canopen::kEpos4ProductCode;
// 3000:01 factory value: digital incremental encoder 1 plus Hall sensors (an EC motor's set).
constexpr std::int64_t kDefaultSensors =
    (canopen::kSensorDigitalHall << 16) | canopen::kSensorDigitalEncoder1;
constexpr std::int64_t kEpos4Revision = 0x01500000;  // firmware 0x0150 in the maxon EDS
// 6502 supported drive modes (CiA 402 bit field): bit 0 PP, bit 2 PV, bit 5 homing, bit 7 CSP,
// bit 8 CSV, bit 9 CST: the modes this emulator runs, the same set 6060 accepts (kModes); 0x3A5,
// as a real EPOS4.
constexpr std::int64_t kSupportedModes =
    (1 << 0) | (1 << 2) | (1 << 5) | (1 << 7) | (1 << 8) | (1 << 9);
// Homing defaults (unverified: our sources give the objects, not every factory value; the EPOS4's
// own default method is 7, a home switch, which this emulator does not run).
constexpr std::int64_t kDefaultHomingMethod = 37;
constexpr std::int64_t kDefaultSwitchSearchSpeed_rpm = 100;
constexpr std::int64_t kDefaultZeroSearchSpeed_rpm = 10;
constexpr std::int64_t kDefaultHomingAcceleration_rpm_s = 1000;
constexpr std::int64_t kDefaultHomingCurrentThreshold_mA = 1000;
constexpr std::int64_t kMaxNominalCurrent_mA = 5000;  // EPOS4 50/5
constexpr std::int64_t kMaxCurrentLimit_mA = 15000;   // EPOS4 50/5 peak (3 x nominal)
// Profile defaults (unverified: our sources give the objects, not the EPOS4's factory values).
constexpr std::int64_t kDefaultMaxProfileVelocity_rpm = 50000;  // = 6080's default
constexpr std::int64_t kDefaultProfileVelocity_rpm = 1000;
constexpr std::int64_t kDefaultProfileAcceleration_rpm_s = 10000;  // = 6084's default
constexpr std::int64_t kPositionWindowOff = kU32Max;  // CiA 402: 6067 = FFFFFFFFh disables it
constexpr std::int64_t kDefaultVelocityWindow_rpm = 100;

constexpr std::array<std::int64_t, 1> kClearOnly{0};
constexpr std::array<std::int64_t, 8> kBitRateCodes{0, 1, 2, 3, 4, 6, 7, 9};
constexpr std::array<std::int64_t, 6> kModes{1, 3, 6, 8, 9, 10};  // PP, PV, homing, CSP, CSV, CST
constexpr std::array<std::int64_t, 7> kHomingMethods{-4, -3, -2, -1,
                                                     33, 34, 37};  // homing_mode.hpp
constexpr std::array<std::int64_t, 1> kLinearRamps{0};  // 6086: trapezoidal only (not sin^2)
constexpr std::array<std::int64_t, 3> kMotorTypes{1, 10, 11};

struct Builder {
  std::vector<Entry> rows;

  Entry& var(std::uint16_t index, std::string_view name, DataType t, Access a, std::int64_t def,
             std::int64_t lo, std::int64_t hi, bool pdo = false) {
    Entry e;
    e.index = index;
    e.sub = 0;
    e.object_name = name;
    e.name = name;
    e.kind = ObjectKind::kVar;
    e.type = t;
    e.access = a;
    e.pdo_mappable = pdo;
    e.min = lo;
    e.max = hi;
    e.default_value = def;
    rows.push_back(e);
    return rows.back();
  }
  Entry& sub(std::uint16_t index, std::uint8_t s, std::string_view object_name, ObjectKind kind,
             std::string_view name, DataType t, Access a, std::int64_t def, std::int64_t lo,
             std::int64_t hi, bool pdo = false) {
    Entry& e = var(index, name, t, a, def, lo, hi, pdo);
    e.sub = s;
    e.object_name = object_name;
    e.kind = kind;
    return e;
  }
  void count(std::uint16_t index, std::string_view object_name, ObjectKind kind, std::uint8_t n) {
    sub(index, 0, object_name, kind, "Highest sub-index supported", DataType::kU8, Access::kRo, n,
        0, kU8Max);
  }
  void text(std::uint16_t index, std::string_view name, std::string_view content) {
    Entry& e = var(index, name, DataType::kVisibleString, Access::kConst, 0, 0, 0);
    e.text = content;
  }
};

std::vector<Entry> build_table() {
  using enum DataType;
  constexpr auto ro = Access::kRo, rw = Access::kRw, cst = Access::kConst;
  constexpr auto rec = ObjectKind::kRecord, arr = ObjectKind::kArray;
  Builder b;

  // Communication profile area (CiA 301).
  b.var(0x1000, "Device type", kU32, ro, kDeviceType, 0, kU32Max);
  b.var(0x1001, "Error register", kU8, ro, 0, 0, kU8Max, true);
  b.sub(0x1003, 0, "Pre-defined error field", arr, "Number of errors", kU8, rw, 0, 0, 5).allowed =
      kClearOnly;
  for (std::uint8_t i = 1; i <= 5; ++i) {
    b.sub(0x1003, i, "Pre-defined error field", arr, "Standard error field", kU32, ro, 0, 0,
          kU32Max);
  }
  b.var(0x1005, "COB-ID SYNC", kU32, cst, canopen::cob::kSync, 0, kU32Max);
  b.text(0x1008, "Manufacturer device name", "EPOS4");
  b.text(0x1009, "Manufacturer hardware version", "hipjoint emulator");
  b.text(0x100A, "Manufacturer software version", "hipjoint EPOS4 emulator, firmware 0x0150");
  b.var(0x1014, "COB-ID EMCY", kU32, ro, canopen::cob::kEmcy, 0, kU32Max).node_relative = true;
  b.count(0x1016, "Consumer heartbeat time", arr, 2);
  for (std::uint8_t i = 1; i <= 2; ++i) {
    b.sub(0x1016, i, "Consumer heartbeat time", arr, "Consumer heartbeat time", kU32, rw, 0, 0,
          0x007FFFFF);
  }
  // 1010/1011:01 read 1: the drive saves / restores on command (CiA 301 7.5.2.13-14); writes take
  // only the "save" / "load" signatures (Epos4Drive::validate_write).
  b.count(0x1010, "Store parameters", arr, 1);
  b.sub(0x1010, 1, "Store parameters", arr, "Save all parameters", kU32, rw, 1, 0, kU32Max);
  b.count(0x1011, "Restore default parameters", arr, 1);
  b.sub(0x1011, 1, "Restore default parameters", arr, "Restore all default parameters", kU32, rw, 1,
        0, kU32Max);
  b.var(0x1017, "Producer heartbeat time", kU16, rw, 0, 0, kU16Max);
  b.count(0x1018, "Identity object", rec, 4);
  b.sub(0x1018, 1, "Identity object", rec, "Vendor-ID", kU32, ro, kMaxonVendorId, 0, kU32Max);
  b.sub(0x1018, 2, "Identity object", rec, "Product code", kU32, ro, kEpos4ProductCode, 0, kU32Max);
  b.sub(0x1018, 3, "Identity object", rec, "Revision number", kU32, ro, kEpos4Revision, 0, kU32Max);
  b.sub(0x1018, 4, "Identity object", rec, "Serial number", kU32, ro, 0, 0, kU32Max);

  static constexpr std::array<std::string_view, 4> kRpdoComm{
      "Receive PDO 1 parameter", "Receive PDO 2 parameter", "Receive PDO 3 parameter",
      "Receive PDO 4 parameter"};
  static constexpr std::array<std::string_view, 4> kRpdoMap{
      "Receive PDO 1 mapping", "Receive PDO 2 mapping", "Receive PDO 3 mapping",
      "Receive PDO 4 mapping"};
  static constexpr std::array<std::string_view, 4> kTpdoComm{
      "Transmit PDO 1 parameter", "Transmit PDO 2 parameter", "Transmit PDO 3 parameter",
      "Transmit PDO 4 parameter"};
  static constexpr std::array<std::string_view, 4> kTpdoMap{
      "Transmit PDO 1 mapping", "Transmit PDO 2 mapping", "Transmit PDO 3 mapping",
      "Transmit PDO 4 mapping"};
  using canopen::pdo_map_entry;
  namespace od = canopen::od;
  // EPOS4 default mappings (docs/epos4-facts.md section 5): RPDOs {6040}, {6040,6060},
  // {6040,607A}, {6040,60FF}; TPDOs {6041}, {6041,6061}, {6041,6064}, {6041,606C}.
  const std::array<std::array<std::uint32_t, 2>, 4> rpdo_defaults{
      {{pdo_map_entry(od::kControlword, 16), 0},
       {pdo_map_entry(od::kControlword, 16), pdo_map_entry(od::kModesOfOperation, 8)},
       {pdo_map_entry(od::kControlword, 16), pdo_map_entry(od::kTargetPosition, 32)},
       {pdo_map_entry(od::kControlword, 16), pdo_map_entry(od::kTargetVelocity, 32)}}};
  const std::array<std::array<std::uint32_t, 2>, 4> tpdo_defaults{
      {{pdo_map_entry(od::kStatusword, 16), 0},
       {pdo_map_entry(od::kStatusword, 16), pdo_map_entry(od::kModesOfOperationDisplay, 8)},
       {pdo_map_entry(od::kStatusword, 16), pdo_map_entry(od::kPositionActual, 32)},
       {pdo_map_entry(od::kStatusword, 16), pdo_map_entry(od::kVelocityActual, 32)}}};

  for (int n = 0; n < 4; ++n) {
    const auto comm = static_cast<std::uint16_t>(0x1400 + n);
    b.count(comm, kRpdoComm[n], rec, 2);
    b.sub(comm, 1, kRpdoComm[n], rec, "COB-ID used by RPDO", kU32, rw, 0x200 + 0x100 * n, 0,
          kU32Max)
        .node_relative = true;
    b.sub(comm, 2, kRpdoComm[n], rec, "Transmission type", kU8, rw, 255, 0, kU8Max);
    const auto map = static_cast<std::uint16_t>(0x1600 + n);
    const std::uint8_t mapped = rpdo_defaults[n][1] == 0 ? 1 : 2;
    b.sub(map, 0, kRpdoMap[n], rec, "Number of mapped objects", kU8, rw, mapped, 0, 8);
    for (std::uint8_t i = 1; i <= 8; ++i) {
      b.sub(map, i, kRpdoMap[n], rec, "Mapped object", kU32, rw,
            i <= 2 ? rpdo_defaults[n][i - 1] : 0, 0, kU32Max);
    }
  }
  for (int n = 0; n < 4; ++n) {
    const auto comm = static_cast<std::uint16_t>(0x1800 + n);
    b.count(comm, kTpdoComm[n], rec, 5);
    const std::int64_t cob = n == 0 ? 0x40000180 : 0xC0000280 + 0x100 * (n - 1);
    b.sub(comm, 1, kTpdoComm[n], rec, "COB-ID used by TPDO", kU32, rw, cob, 0, kU32Max)
        .node_relative = true;
    b.sub(comm, 2, kTpdoComm[n], rec, "Transmission type", kU8, rw, 255, 0, kU8Max);
    b.sub(comm, 3, kTpdoComm[n], rec, "Inhibit time", kU16, rw, 10, 0, kU16Max);
    b.sub(comm, 5, kTpdoComm[n], rec, "Event timer", kU16, rw, 0, 0, kU16Max);
    const auto map = static_cast<std::uint16_t>(0x1A00 + n);
    const std::uint8_t mapped = tpdo_defaults[n][1] == 0 ? 1 : 2;
    b.sub(map, 0, kTpdoMap[n], rec, "Number of mapped objects", kU8, rw, mapped, 0, 8);
    for (std::uint8_t i = 1; i <= 8; ++i) {
      b.sub(map, i, kTpdoMap[n], rec, "Mapped object", kU32, rw,
            i <= 2 ? tpdo_defaults[n][i - 1] : 0, 0, kU32Max);
    }
  }

  // Manufacturer-specific area (EPOS4).
  b.var(0x2000, "Node-ID", kU8, rw, 1, 1, canopen::kMaxNodeId);
  b.var(0x2001, "CAN bit rate", kU8, rw, 0, 0, 9).allowed = kBitRateCodes;
  b.count(0x3000, "Axis configuration", rec, 4);
  b.sub(0x3000, 1, "Axis configuration", rec, "Sensors configuration", kU32, rw, kDefaultSensors, 0,
        kU32Max);
  b.sub(0x3000, 4, "Axis configuration", rec, "Axis configuration miscellaneous", kU32, rw, 0, 0,
        kU32Max);
  b.count(0x3001, "Motor data", rec, 5);
  b.sub(0x3001, 1, "Motor data", rec, "Nominal current", kU32, rw, 5000, 0, kMaxNominalCurrent_mA);
  b.sub(0x3001, 2, "Motor data", rec, "Output current limit", kU32, rw, 15000, 0,
        kMaxCurrentLimit_mA);
  b.sub(0x3001, 3, "Motor data", rec, "Number of pole pairs", kU8, rw, 1, 1, kU8Max);
  b.sub(0x3001, 4, "Motor data", rec, "Thermal time constant winding", kU16, rw, 40, 1, kU16Max);
  b.sub(0x3001, 5, "Motor data", rec, "Torque constant", kU32, rw, 0, 0, kU32Max);
  b.count(0x3002, "Electrical system parameters", rec, 2);
  b.sub(0x3002, 1, "Electrical system parameters", rec, "Motor resistance", kU32, rw, 0, 0,
        kU32Max);
  b.sub(0x3002, 2, "Electrical system parameters", rec, "Motor inductance", kU16, rw, 0, 0,
        kU16Max);
  b.count(0x3003, "Gear configuration", rec, 3);
  b.sub(0x3003, 1, "Gear configuration", rec, "Gear reduction numerator", kU32, rw, 1, 1, kU32Max);
  b.sub(0x3003, 2, "Gear configuration", rec, "Gear reduction denominator", kU32, rw, 1, 1,
        kU32Max);
  b.sub(0x3003, 3, "Gear configuration", rec, "Max gear input speed", kU32, rw, 100000, 1, kU32Max);
  b.var(0x30B1, "Home position", kI32, rw, 0, kI32Min, kI32Max);
  b.var(0x30B2, "Current threshold for homing mode", kU16, rw, kDefaultHomingCurrentThreshold_mA, 0,
        kU16Max);
  b.count(0x3010, "Digital incremental encoder 1", rec, 2);
  b.sub(0x3010, 1, "Digital incremental encoder 1", rec, "Number of pulses", kU32, rw, 500, 1,
        0x1FFFFFFF);
  b.sub(0x3010, 2, "Digital incremental encoder 1", rec, "Type", kU16, rw, 0, 0, kU16Max);
  // Current controller gains (unverified factory values: our sources give the units only).
  b.count(0x30A0, "Current control parameter set", rec, 2);
  b.sub(0x30A0, 1, "Current control parameter set", rec, "Current controller P gain", kU32, rw, 0,
        0, kU32Max);
  b.sub(0x30A0, 2, "Current control parameter set", rec, "Current controller I gain", kU32, rw, 0,
        0, kU32Max);
  b.count(0x30D1, "Current actual values", rec, 2);
  b.sub(0x30D1, 1, "Current actual values", rec, "Current actual value averaged", kI32, ro, 0,
        kI32Min, kI32Max, true);
  b.sub(0x30D1, 2, "Current actual values", rec, "Current actual value", kI32, ro, 0, kI32Min,
        kI32Max, true);

  // Device profile area (CiA 402).
  b.var(0x603F, "Error code", kU16, ro, 0, 0, kU16Max, true);
  b.var(0x6040, "Controlword", kU16, rw, 0, 0, kU16Max, true);
  b.var(0x6041, "Statusword", kU16, ro, 0, 0, kU16Max, true);
  b.var(0x6007, "Abort connection option code", kI16, rw, 3, 0, 3);
  b.var(0x605A, "Quick stop option code", kI16, rw, 6, 0, 8);
  b.var(0x605B, "Shutdown option code", kI16, rw, 0, 0, 1);
  b.var(0x605C, "Disable operation option code", kI16, rw, 1, 0, 1);
  b.var(0x605E, "Fault reaction option code", kI16, rw, 2, 0, 2);
  b.var(0x6060, "Modes of operation", kI8, rw, 1, kI8Min, kI8Max, true).allowed = kModes;
  b.var(0x6061, "Modes of operation display", kI8, ro, 1, kI8Min, kI8Max, true);
  b.var(0x6062, "Position demand value", kI32, ro, 0, kI32Min, kI32Max, true);
  b.var(0x6064, "Position actual value", kI32, ro, 0, kI32Min, kI32Max, true);
  b.var(0x6065, "Following error window", kU32, rw, 2000, 0, kU32Max);
  b.var(0x6067, "Position window", kU32, rw, kPositionWindowOff, 0, kU32Max);
  b.var(0x6068, "Position window time", kU16, rw, 0, 0, kU16Max);
  b.var(0x606B, "Velocity demand value", kI32, ro, 0, kI32Min, kI32Max, true);
  b.var(0x606C, "Velocity actual value", kI32, ro, 0, kI32Min, kI32Max, true);
  b.var(0x606D, "Velocity window", kU16, rw, kDefaultVelocityWindow_rpm, 0, kU16Max);
  b.var(0x606E, "Velocity window time", kU16, rw, 0, 0, kU16Max);
  b.var(0x6071, "Target torque", kI16, rw, 0, kI16Min, kI16Max, true);
  b.var(0x6076, "Motor rated torque", kU32, rw, 0, 0, kU32Max);
  b.var(0x6077, "Torque actual value", kI16, ro, 0, kI16Min, kI16Max, true);
  b.var(0x607A, "Target position", kI32, rw, 0, kI32Min, kI32Max, true);
  b.var(0x607C, "Home offset", kI32, rw, 0, kI32Min, kI32Max);
  b.var(0x607F, "Max profile velocity", kU32, rw, kDefaultMaxProfileVelocity_rpm, 1, kI32Max);
  b.var(0x6080, "Max motor speed", kU32, rw, 50000, 1, kI32Max);
  b.var(0x6081, "Profile velocity", kU32, rw, kDefaultProfileVelocity_rpm, 1, kI32Max, true);
  b.var(0x6083, "Profile acceleration", kU32, rw, kDefaultProfileAcceleration_rpm_s, 1, kI32Max,
        true);
  b.var(0x6084, "Profile deceleration", kU32, rw, 10000, 1, kI32Max, true);
  b.var(0x6085, "Quick stop deceleration", kU32, rw, 10000, 1, kI32Max);
  b.var(0x6086, "Motion profile type", kI16, rw, 0, kI16Min, kI16Max).allowed = kLinearRamps;
  b.var(0x6098, "Homing method", kI8, rw, kDefaultHomingMethod, kI8Min, kI8Max).allowed =
      kHomingMethods;
  b.count(0x6099, "Homing speeds", arr, 2);
  b.sub(0x6099, 1, "Homing speeds", arr, "Speed for switch search", kU32, rw,
        kDefaultSwitchSearchSpeed_rpm, 1, kI32Max);
  b.sub(0x6099, 2, "Homing speeds", arr, "Speed for zero search", kU32, rw,
        kDefaultZeroSearchSpeed_rpm, 1, kI32Max);
  b.var(0x609A, "Homing acceleration", kU32, rw, kDefaultHomingAcceleration_rpm_s, 1, kI32Max);
  b.var(0x60B1, "Velocity offset", kI32, rw, 0, kI32Min, kI32Max, true);
  b.var(0x60B2, "Torque offset", kI16, rw, 0, kI16Min, kI16Max, true);
  b.count(0x60C2, "Interpolation time period", rec, 2);
  b.sub(0x60C2, 1, "Interpolation time period", rec, "Interpolation time period value", kU8, rw, 0,
        0, kU8Max);
  b.sub(0x60C2, 2, "Interpolation time period", rec, "Interpolation time index", kI8, rw, -3, -3,
        -3);
  b.var(0x60F4, "Following error actual value", kI32, ro, 0, kI32Min, kI32Max, true);
  b.var(0x60FF, "Target velocity", kI32, rw, 0, kI32Min, kI32Max, true);
  b.var(0x6402, "Motor type", kU16, rw, 10, 0, kU16Max).allowed = kMotorTypes;
  b.var(0x6502, "Supported drive modes", kU32, ro, kSupportedModes, 0, kU32Max);

  std::sort(b.rows.begin(), b.rows.end(), [](const Entry& x, const Entry& y) {
    return x.index != y.index ? x.index < y.index : x.sub < y.sub;
  });
  return b.rows;
}

}  // namespace

std::span<const Entry> epos4_entries() noexcept {
  static const std::vector<Entry> table = build_table();
  return table;
}

}  // namespace hip::sim::epos
