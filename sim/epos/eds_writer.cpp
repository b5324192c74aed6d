// sim/epos/eds_writer.cpp: CiA 306 EDS sections [FileInfo], [DeviceInfo], [DummyUsage],
// [Comments], the three object lists and one section per object / sub-index.
#include "sim/epos/eds_writer.hpp"

#include <fmt/format.h>

#include <map>
#include <vector>

#include "sim/epos/object_dictionary.hpp"

namespace hip::sim::epos {

namespace {

std::string_view access_name(Access a) {
  switch (a) {
    case Access::kRo:
      return "ro";
    case Access::kWo:
      return "wo";
    case Access::kRw:
      return "rw";
    case Access::kConst:
      return "const";
  }
  return "ro";
}

std::string number(const Entry& e, std::int64_t v) {
  if (is_signed(e.type)) return fmt::format("{}", v);
  return fmt::format("0x{:X}", static_cast<std::uint64_t>(v));
}

// The data type's own range; limits are only written when the entry is narrower.
std::pair<std::int64_t, std::int64_t> type_range(DataType t) {
  switch (t) {
    case DataType::kI8:
      return {-128, 127};
    case DataType::kI16:
      return {-32768, 32767};
    case DataType::kI32:
      return {-2147483648LL, 2147483647LL};
    case DataType::kU8:
      return {0, 0xFF};
    case DataType::kU16:
      return {0, 0xFFFF};
    case DataType::kU32:
      return {0, 0xFFFFFFFFLL};
    case DataType::kVisibleString:
      return {0, 0};
  }
  return {0, 0};
}

void write_variable(std::string& out, const std::string& section, const Entry& e) {
  out += fmt::format("[{}]\nParameterName={}\nObjectType=0x7\nDataType=0x{:04X}\nAccessType={}\n",
                     section, e.name, static_cast<unsigned>(e.type), access_name(e.access));
  if (e.type == DataType::kVisibleString) {
    out += fmt::format("DefaultValue={}\n", e.text);
  } else if (e.node_relative) {
    out +=
        fmt::format("DefaultValue=$NODEID+0x{:X}\n", static_cast<std::uint64_t>(e.default_value));
  } else {
    out += fmt::format("DefaultValue={}\n", number(e, e.default_value));
  }
  const auto [lo, hi] = type_range(e.type);
  if (e.type != DataType::kVisibleString && (e.min != lo || e.max != hi)) {
    out += fmt::format("LowLimit={}\nHighLimit={}\n", number(e, e.min), number(e, e.max));
  }
  out += fmt::format("PDOMapping={}\n\n", e.pdo_mappable ? 1 : 0);
}

void write_list(std::string& out, std::string_view name, const std::vector<std::uint16_t>& list) {
  out += fmt::format("[{}]\nSupportedObjects={}\n", name, list.size());
  for (std::size_t i = 0; i < list.size(); ++i) out += fmt::format("{}=0x{:04X}\n", i + 1, list[i]);
  out += "\n";
}

}  // namespace

std::string write_eds() {
  const auto entries = epos4_entries();
  std::map<std::uint16_t, std::vector<const Entry*>> objects;
  for (const Entry& e : entries) objects[e.index].push_back(&e);

  std::vector<std::uint16_t> mandatory, optional, manufacturer;
  for (const auto& [index, subs] : objects) {
    if (index == 0x1000 || index == 0x1001 || index == 0x1018) {
      mandatory.push_back(index);
    } else if (index >= 0x2000 && index <= 0x5FFF) {
      manufacturer.push_back(index);
    } else {
      optional.push_back(index);
    }
  }

  std::string out;
  out +=
      "[FileInfo]\nFileName=epos4_emulator.eds\nFileVersion=1\nFileRevision=0\nEDSVersion=4.0\n"
      "Description=hipjoint EPOS4 emulator (sim/epos): object dictionary subset for CSP/CSV/CST\n"
      "CreationTime=12:00PM\nCreationDate=12-14-2026\nCreatedBy=hipjoint epos-sim\n"
      "ModificationTime=12:00PM\nModificationDate=12-14-2026\nModifiedBy=hipjoint epos-sim\n\n";
  const auto ident = [&](std::uint8_t sub) {
    for (const Entry& e : entries) {
      if (e.index == 0x1018 && e.sub == sub) return static_cast<std::uint64_t>(e.default_value);
    }
    return std::uint64_t{0};
  };
  out += fmt::format(
      "[DeviceInfo]\nVendorName=maxon motor ag (emulated by hipjoint)\nVendorNumber=0x{:08X}\n"
      "ProductName=EPOS4 emulator\nProductNumber=0x{:08X}\nRevisionNumber=0x{:08X}\nOrderCode=\n"
      "BaudRate_10=0\nBaudRate_20=1\nBaudRate_50=1\nBaudRate_125=1\nBaudRate_250=1\n"
      "BaudRate_500=1\nBaudRate_800=1\nBaudRate_1000=1\nSimpleBootUpMaster=0\n"
      "SimpleBootUpSlave=1\nGranularity=8\nDynamicChannelsSupported=0\nGroupMessaging=0\n"
      "NrOfRXPDO=4\nNrOfTXPDO=4\nLSS_Supported=0\n\n",
      ident(1), ident(2), ident(3));
  out += "[DummyUsage]\n";
  for (int i = 1; i <= 7; ++i) out += fmt::format("Dummy{:04X}=0\n", i);
  out +=
      "\n[Comments]\nLines=2\nLine1=Generated from the emulator's object table "
      "(sim/epos/od_table.cpp).\n"
      "Line2=Values marked unverified in the source are named constants there.\n\n";
  write_list(out, "MandatoryObjects", mandatory);
  write_list(out, "OptionalObjects", optional);
  write_list(out, "ManufacturerObjects", manufacturer);

  for (const auto& [index, subs] : objects) {
    const Entry& first = *subs.front();
    const std::string section = fmt::format("{:04X}", index);
    if (first.kind == ObjectKind::kVar) {
      write_variable(out, section, first);
      continue;
    }
    // SubNumber counts the sub-indices present; sub 0 gives the highest one supported.
    out += fmt::format("[{}]\nParameterName={}\nObjectType=0x{:X}\nSubNumber={}\n\n", section,
                       first.object_name, static_cast<unsigned>(first.kind), subs.size());
    for (const Entry* e : subs) write_variable(out, fmt::format("{}sub{:X}", section, e->sub), *e);
  }
  return out;
}

}  // namespace hip::sim::epos
