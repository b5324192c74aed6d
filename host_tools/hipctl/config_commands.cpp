// host_tools/hipctl/config_commands.cpp: `hipctl config dump NODE > FILE` and `hipctl config
// restore NODE FILE`: save and restore the drive parameters the controller relies on
// (drive_parameter_set.hpp), as EPOS Studio's parameter export/import does.
//
// File format: one `INDEX:SUB TYPE VALUE` per line ("0x6060:00 i8 10"), `#` starts a comment.
// Restore order (CiA 301 7.5.2.35-38, and the EPOS4's rules): the drive is put into NMT
// Pre-operational (mappings change only there), plain parameters are written in file order and
// derived ones (6076) after them; then per PDO: its COB-ID with bit 31 set (PDO invalid), the
// mapping count 0, the entries, the count, the other communication parameters, and the COB-ID
// as saved. Every object is then read back and compared; the file is parsed completely before
// the first frame goes out, so a malformed file changes nothing. The drive is left in
// Pre-operational (the controller's start-up starts it again).
// Restore refuses while a controller runs the bus (its SYNC or heartbeat heard in the first
// 0.1 s, bus_owner.hpp): taking a drive to Pre-operational under a running controller stops its
// PDOs mid-cycle, and the drive's state machine refuses some writes while it is powered. Nothing
// is sent then; stop hip-firmware (Ctrl-C disables the drives), restore, start it again.
#include <fmt/core.h>

#include <chrono>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "firmware/canopen/cia301.hpp"
#include "firmware/port/linux/cli_checks.hpp"
#include "hal/linux/monotonic_clock.hpp"
#include "hal/linux/text_file.hpp"
#include "host_tools/hipctl/bus_arg.hpp"
#include "host_tools/hipctl/bus_owner.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/commands.hpp"
#include "host_tools/hipctl/drive_parameter_set.hpp"
#include "host_tools/hipctl/sdo_session.hpp"
#include "host_tools/hipctl/sdo_value.hpp"

namespace hip::tools {

namespace {

constexpr double kOwnerListen_s = 0.1;  // ten controller heartbeat periods, a hundred SYNCs

constexpr const char* kExitCodes =
    "Exit codes: 0 ok, 1 SDO abort (printed by name), no answer, a read-back that differs or "
    "(restore) a "
    "controller running the drives, "
    "2 bad input (node, malformed file: line and column named).";

struct ConfigLine {
  canopen::ObjectAddress object;
  SdoType type;
  std::string value;
  std::vector<std::uint8_t> bytes;
  int line = 0;
};

bool is_comm(std::uint16_t i) {
  return (i >= 0x1400 && i <= 0x15FF) || (i >= 0x1800 && i <= 0x19FF);
}
bool is_mapping(std::uint16_t i) {
  return (i >= 0x1600 && i <= 0x17FF) || (i >= 0x1A00 && i <= 0x1BFF);
}
bool hex_style(canopen::ObjectAddress a) {
  return is_comm(a.index) ? a.sub == 1 : is_mapping(a.index) ? a.sub != 0 : a.index == 0x1016;
}

std::vector<ConfigLine> parse_config(const std::string& path) {
  const hal::TextFileResult file = hal::read_text_file(path, "drive configuration file");
  if (!file) throw BadInput(file.error);
  std::istringstream in(file.text);
  std::vector<ConfigLine> out;
  std::string text;
  int n = 0;
  while (std::getline(in, text)) {
    ++n;
    if (const auto hash = text.find('#'); hash != std::string::npos) text.resize(hash);
    // Tokens with their 1-based columns, so an error names line and column.
    std::vector<std::pair<std::string, int>> tok;
    for (std::size_t i = 0; i < text.size();) {
      if (text[i] == ' ' || text[i] == '\t' || text[i] == '\r') {
        ++i;
        continue;
      }
      std::size_t j = i;
      while (j < text.size() && text[j] != ' ' && text[j] != '\t' && text[j] != '\r') ++j;
      tok.emplace_back(text.substr(i, j - i), static_cast<int>(i + 1));
      i = j;
    }
    if (tok.empty()) continue;
    auto where = [&](int col) { return fmt::format("{}:{}:{}", path, n, col); };
    if (tok.size() != 3) {
      const int col = tok.size() > 3 ? tok[3].second : static_cast<int>(text.size() + 1);
      throw BadInput(fmt::format("{}: expected `INDEX:SUB TYPE VALUE`, got {} field(s)", where(col),
                                 tok.size()));
    }
    ConfigLine l;
    l.line = n;
    try {
      l.object = parse_object_address(tok[0].first);
    } catch (const BadInput& e) {
      throw BadInput(fmt::format("{}: {}", where(tok[0].second), e.what()));
    }
    const auto t = parse_sdo_type(tok[1].first);
    if (!t)
      throw BadInput(fmt::format("{}: type '{}': expected u8, u16, u32, i8, i16, i32 or str",
                                 where(tok[1].second), tok[1].first));
    l.type = *t;
    l.value = tok[2].first;
    try {
      l.bytes = encode_sdo_value("value", l.type, l.value);
    } catch (const BadInput& e) {
      throw BadInput(fmt::format("{}: {}", where(tok[2].second), e.what()));
    }
    for (const ConfigLine& o : out) {
      if (o.object == l.object) {
        throw BadInput(fmt::format("{}: {} already given on line {}", where(tok[0].second),
                                   format_object_address(l.object), o.line));
      }
    }
    out.push_back(std::move(l));
  }
  if (out.empty()) throw BadInput(fmt::format("{}: no parameters in the file", path));
  return out;
}

void run_dump(const std::string& bus_spec, const std::string& node_text, double timeout) {
  const canopen::NodeId node = parse_node_id(node_text);
  auto bus = open_bus_or_throw(bus_spec);
  SdoSession sdo(*bus, node, timeout);
  std::string out = fmt::format(
      "# hipctl config dump: node {} on {}\n# INDEX:SUB TYPE VALUE  # name\n", node, bus_spec);
  for (const DriveParameter& p : drive_parameter_set()) {
    const SdoOutcome r = sdo.read(p.object);
    if (!r.ok) {
      if (r.error.find("does not exist") != std::string::npos) {
        out += fmt::format("# {} ({}) not present on this drive\n", format_object_address(p.object),
                           p.name);
        continue;
      }
      throw Failure(r.error);  // nothing printed: a partial dump would restore a partial drive
    }
    out += fmt::format("{} {} {}  # {}\n", format_object_address(p.object), sdo_type_name(p.type),
                       decode_sdo_value(p.type, r.data, hex_style(p.object)), p.name);
  }
  fmt::print("{}", out);
}

void write_or_throw(SdoSession& sdo, canopen::ObjectAddress obj,
                    const std::vector<std::uint8_t>& bytes) {
  const SdoOutcome r = sdo.write(obj, bytes);
  if (!r.ok) throw Failure(fmt::format("restore stopped: {}", r.error));
}

void run_restore(const std::string& bus_spec, const std::string& node_text, const std::string& path,
                 double timeout) {
  const canopen::NodeId node = parse_node_id(node_text);
  const std::vector<ConfigLine> lines = parse_config(path);
  auto bus = open_bus_or_throw(bus_spec);
  if (const auto who = running_controller(*bus, kOwnerListen_s)) {
    throw Failure(fmt::format(
        "restore refused: a controller is running the drives on {} ({} heard); stop it "
        "first (hip-firmware: Ctrl-C disables the drives), then restore and start it again; "
        "nothing was written",
        bus_spec, *who));
  }
  SdoSession sdo(*bus, node, timeout);

  hal::CanFrame nmt;
  nmt.id = canopen::cob::kNmt;
  nmt.len = 2;
  nmt.data[0] = static_cast<std::uint8_t>(canopen::NmtCommand::kEnterPreOperational);
  nmt.data[1] = node;
  if (bus->send(nmt) != hal::SendStatus::kOk)
    throw Failure(fmt::format("bus '{}': send failed", bus_spec));
  std::this_thread::sleep_for(std::chrono::milliseconds(20));

  for (const ConfigLine& l : lines) {
    if (!is_comm(l.object.index) && !is_mapping(l.object.index) &&
        l.object != canopen::od::kMotorRatedTorque) {
      write_or_throw(sdo, l.object, l.bytes);
    }
  }
  for (const ConfigLine& l : lines) {
    if (l.object == canopen::od::kMotorRatedTorque) write_or_throw(sdo, l.object, l.bytes);
  }
  // PDOs, keyed by their communication index (mapping index - 0x200).
  std::map<std::uint16_t, std::vector<const ConfigLine*>> comm;
  std::map<std::uint16_t, std::vector<const ConfigLine*>> mapping;
  for (const ConfigLine& l : lines) {
    if (is_comm(l.object.index)) comm[l.object.index].push_back(&l);
    if (is_mapping(l.object.index))
      mapping[static_cast<std::uint16_t>(l.object.index - 0x200)].push_back(&l);
  }
  std::vector<std::uint16_t> pdos;
  for (const auto& [k, v] : comm) pdos.push_back(k);
  for (const auto& [k, v] : mapping)
    if (!comm.count(k)) pdos.push_back(k);
  for (std::uint16_t c : pdos) {
    const ConfigLine* cob = nullptr;
    for (const ConfigLine* l : comm[c])
      if (l->object.sub == 1) cob = l;
    if (cob) {
      std::vector<std::uint8_t> invalid = cob->bytes;
      if (invalid.size() == 4) invalid[3] |= 0x80;
      write_or_throw(sdo, cob->object, invalid);
    }
    const ConfigLine* count = nullptr;
    for (const ConfigLine* l : mapping[c])
      if (l->object.sub == 0) count = l;
    if (count)
      write_or_throw(sdo, count->object, std::vector<std::uint8_t>(count->bytes.size(), 0));
    for (const ConfigLine* l : mapping[c])
      if (l->object.sub != 0) write_or_throw(sdo, l->object, l->bytes);
    if (count) write_or_throw(sdo, count->object, count->bytes);
    for (const ConfigLine* l : comm[c])
      if (l->object.sub != 1) write_or_throw(sdo, l->object, l->bytes);
    if (cob) write_or_throw(sdo, cob->object, cob->bytes);
  }

  int differ = 0;
  std::string first;
  for (const ConfigLine& l : lines) {
    const SdoOutcome r = sdo.read(l.object);
    if (!r.ok) throw Failure(fmt::format("verify: {}", r.error));
    if (r.data != l.bytes) {
      if (differ++ == 0) {
        first = fmt::format(
            "{} reads {}, the file says {}", format_object_address(l.object),
            r.data.size() == l.bytes.size() ? decode_sdo_value(l.type, r.data) : "another size",
            l.value);
      }
    }
  }
  if (differ)
    throw Failure(
        fmt::format("verify: {} object(s) differ after the restore, first: {}", differ, first));
  fmt::print("node {}: {} objects written and verified; the drive is in NMT pre-operational\n",
             node, lines.size());
}

}  // namespace

void add_config_commands(CLI::App& app) {
  auto* cfg = app.add_subcommand("config", "save and restore a drive's parameters (text file)");
  cfg->require_subcommand(1);
  cfg->footer(kExitCodes);
  struct Args {
    std::string bus = kDefaultBus;
    std::string node;
    std::string file;
    double timeout = 0.5;
  };
  auto a = std::make_shared<Args>();
  auto* dump =
      cfg->add_subcommand("dump", "print the drive's parameters as `INDEX:SUB TYPE VALUE` lines");
  dump->add_option("--bus", a->bus, kBusHelp)->capture_default_str();
  dump->add_option("NODE", a->node, "drive node id 1..127")->required();
  dump->add_option("--timeout", a->timeout, "seconds to wait for each SDO answer")
      ->capture_default_str()
      ->check(port::timeout_seconds());
  dump->footer(kExitCodes);
  dump->callback([a] { run_dump(a->bus, a->node, a->timeout); });

  auto b = std::make_shared<Args>();
  auto* restore = cfg->add_subcommand(
      "restore", "write a dump back (pre-operational, mappings in a valid order) and verify");
  restore->add_option("--bus", b->bus, kBusHelp)->capture_default_str();
  restore->add_option("NODE", b->node, "drive node id 1..127")->required();
  restore->add_option("FILE", b->file, "a file written by `config dump`")->required();
  restore->add_option("--timeout", b->timeout, "seconds to wait for each SDO answer")
      ->capture_default_str()
      ->check(port::timeout_seconds());
  restore->footer(kExitCodes);
  restore->callback([b] { run_restore(b->bus, b->node, b->file, b->timeout); });
}

}  // namespace hip::tools
