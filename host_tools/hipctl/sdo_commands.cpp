// host_tools/hipctl/sdo_commands.cpp: `hipctl sdo read NODE INDEX[:SUB]` and `hipctl sdo write
// NODE INDEX[:SUB] VALUE [--type T]`, commissioning access to any drive's object dictionary as
// in maxon's EPOS Studio (CiA 301 7.2.4 SDO). A read prints one line in the `config` file format
// ("0x6060:00 i8 10"); without --type the type is the unsigned integer of the size the drive
// answered. A write without --type reads the object first and writes the size it holds, so a
// value never goes out with a length the drive aborts ("length does not match").
#include <fmt/core.h>

#include <memory>
#include <string>

#include "firmware/port/linux/cli_checks.hpp"
#include "host_tools/hipctl/bus_arg.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/commands.hpp"
#include "host_tools/hipctl/sdo_session.hpp"
#include "host_tools/hipctl/sdo_value.hpp"

namespace hip::tools {

namespace {

constexpr const char* kExitCodes =
    "Exit codes: 0 ok, 1 SDO abort (printed by name) or no answer, 2 bad input.";

struct SdoArgs {
  std::string bus = kDefaultBus;
  std::string node;
  std::string object;
  std::string value;
  std::string type;
  double timeout = 0.5;
};

SdoType type_or_throw(const std::string& name) {
  const auto t = parse_sdo_type(name);
  if (!t)
    throw BadInput(fmt::format("--type '{}': expected u8, u16, u32, i8, i16, i32 or str", name));
  return *t;
}

SdoType type_by_size(std::size_t n) {
  switch (n) {
    case 1:
      return SdoType::kU8;
    case 2:
      return SdoType::kU16;
    case 4:
      return SdoType::kU32;
    default:
      return SdoType::kStr;
  }
}

void run_read(const SdoArgs& a) {
  const canopen::NodeId node = parse_node_id(a.node);
  const canopen::ObjectAddress obj = parse_object_address(a.object);
  const std::optional<SdoType> type =
      a.type.empty() ? std::nullopt : std::optional(type_or_throw(a.type));
  if (a.timeout <= 0) throw BadInput("--timeout: must be positive");
  auto bus = open_bus_or_throw(a.bus);
  SdoSession sdo(*bus, node, a.timeout);
  const SdoOutcome r = sdo.read(obj);
  if (!r.ok) throw Failure(r.error);
  const SdoType t = type ? *type : type_by_size(r.data.size());
  fmt::print("{} {} {}\n", format_object_address(obj), sdo_type_name(t),
             decode_sdo_value(t, r.data));
}

void run_write(const SdoArgs& a) {
  const canopen::NodeId node = parse_node_id(a.node);
  const canopen::ObjectAddress obj = parse_object_address(a.object);
  if (a.timeout <= 0) throw BadInput("--timeout: must be positive");
  std::optional<SdoType> type =
      a.type.empty() ? std::nullopt : std::optional(type_or_throw(a.type));
  if (type) encode_sdo_value("VALUE", *type, a.value);  // bad input before touching the bus
  auto bus = open_bus_or_throw(a.bus);
  SdoSession sdo(*bus, node, a.timeout);
  if (!type) {
    const SdoOutcome probe = sdo.read(obj);
    if (!probe.ok) throw Failure(probe.error + " (give --type to write without reading first)");
    SdoType t = type_by_size(probe.data.size());
    if (!a.value.empty() && a.value[0] == '-') {
      t = t == SdoType::kU8    ? SdoType::kI8
          : t == SdoType::kU16 ? SdoType::kI16
          : t == SdoType::kU32 ? SdoType::kI32
                               : t;
    }
    type = t;
  }
  const auto bytes = encode_sdo_value("VALUE", *type, a.value);
  const SdoOutcome r = sdo.write(obj, bytes);
  if (!r.ok) throw Failure(r.error);
  fmt::print("{} {} {} written\n", format_object_address(obj), sdo_type_name(*type), a.value);
}

void add_common(CLI::App* cmd, SdoArgs& a) {
  cmd->add_option("--bus", a.bus, kBusHelp)->capture_default_str();
  cmd->add_option("NODE", a.node, "drive node id 1..127")->required();
  cmd->add_option("OBJECT", a.object, "INDEX[:SUB] in hex, e.g. 6060 or 1A00:01")->required();
  cmd->add_option("--timeout", a.timeout, "seconds to wait for each SDO answer")
      ->capture_default_str()
      ->check(port::timeout_seconds());
  cmd->footer(kExitCodes);
}

}  // namespace

void add_sdo_commands(CLI::App& app) {
  auto* sdo = app.add_subcommand("sdo", "read and write a drive's object dictionary (CiA 301 SDO)");
  sdo->require_subcommand(1);
  sdo->footer(kExitCodes);

  auto ra = std::make_shared<SdoArgs>();
  auto* read = sdo->add_subcommand("read", "read one object: prints `INDEX:SUB TYPE VALUE`");
  add_common(read, *ra);
  read->add_option("--type", ra->type, "u8|u16|u32|i8|i16|i32|str (default: unsigned by size)");
  read->callback([ra] { run_read(*ra); });

  auto wa = std::make_shared<SdoArgs>();
  auto* write = sdo->add_subcommand("write", "write one object");
  add_common(write, *wa);
  write->add_option("VALUE", wa->value, "decimal, 0x-hex, or text for --type str")->required();
  write->add_option("--type", wa->type,
                    "u8|u16|u32|i8|i16|i32|str (default: the size the drive holds)");
  write->callback([wa] { run_write(*wa); });
}

}  // namespace hip::tools
