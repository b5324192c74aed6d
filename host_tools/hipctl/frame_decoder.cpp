// host_tools/hipctl/frame_decoder.cpp: see frame_decoder.hpp.
#include "host_tools/hipctl/frame_decoder.hpp"

#include <fmt/core.h>

#include "firmware/app/host_frame_check.hpp"
#include "firmware/app/host_protocol.hpp"
#include "firmware/canopen/cia301.hpp"
#include "firmware/canopen/cia402.hpp"
#include "firmware/canopen/epos4_objects.hpp"
#include "firmware/canopen/pdo_layout.hpp"
#include "firmware/control/fault_codes.hpp"
#include "firmware/control/mode_machine.hpp"

namespace hip::tools {

namespace {

namespace co = canopen;
namespace host = app::host;

std::uint32_t le(const hal::CanFrame& f, int at, int n) {
  std::uint32_t v = 0;
  for (int i = 0; i < n && at + i < f.len; ++i) v |= std::uint32_t{f.data[at + i]} << (8 * i);
  return v;
}

std::string hex_bytes(const hal::CanFrame& f) {
  std::string s;
  for (int i = 0; i < f.len; ++i) s += fmt::format("{}{:02X}", i ? " " : "", f.data[i]);
  return s;
}

std::string nmt_state_name(std::uint8_t s) {
  switch (static_cast<co::NmtState>(s & 0x7F)) {
    case co::NmtState::kBootUp:
      return "boot-up";
    case co::NmtState::kStopped:
      return "stopped";
    case co::NmtState::kOperational:
      return "operational";
    case co::NmtState::kPreOperational:
      return "pre-operational";
  }
  return fmt::format("state 0x{:02X}", s);
}

std::string decode_nmt(const hal::CanFrame& f) {
  if (f.len != 2) return fmt::format("NMT malformed ({} bytes)", f.len);
  std::string what;
  switch (static_cast<co::NmtCommand>(f.data[0])) {
    case co::NmtCommand::kStart:
      what = "start";
      break;
    case co::NmtCommand::kStop:
      what = "stop";
      break;
    case co::NmtCommand::kEnterPreOperational:
      what = "enter pre-operational";
      break;
    case co::NmtCommand::kResetNode:
      what = "reset node";
      break;
    case co::NmtCommand::kResetCommunication:
      what = "reset communication";
      break;
    default:
      what = fmt::format("command 0x{:02X}", f.data[0]);
  }
  return fmt::format("NMT {} {}", what,
                     f.data[1] == 0 ? std::string("all nodes") : fmt::format("node {}", f.data[1]));
}

std::string sdo_object(const hal::CanFrame& f) {
  return fmt::format("0x{:04X}:{:02X}", le(f, 1, 2), f.data[3]);
}

std::string sdo_abort(const hal::CanFrame& f) {
  const std::uint32_t code = le(f, 4, 4);
  return fmt::format("abort {} 0x{:08X} {}", sdo_object(f), code,
                     co::sdo_abort_name(static_cast<co::SdoAbort>(code)));
}

std::string expedited_value(const hal::CanFrame& f) {
  const std::uint8_t cs = f.data[0];
  if (!(cs & 0x02)) return fmt::format("segmented, {} bytes", (cs & 0x01) ? le(f, 4, 4) : 0);
  const int n = (cs & 0x01) ? 4 - ((cs >> 2) & 0x03) : 4;
  const std::uint32_t v = le(f, 4, n);
  return fmt::format("= {} (0x{:0{}X}, {} byte{})", v, v, 2 * n, n, n == 1 ? "" : "s");
}

std::string decode_sdo(const hal::CanFrame& f, bool request, co::NodeId node) {
  const std::string head = fmt::format("SDO {} {}", request ? "request to" : "response from", node);
  if (f.len != 8) return fmt::format("{} malformed ({} bytes)", head, f.len);
  const std::uint8_t cs = f.data[0];
  const int ccs = cs >> 5;
  if (ccs == 4) return fmt::format("{} {}", head, sdo_abort(f));
  if (request) {
    switch (ccs) {
      case 1:
        return fmt::format("{} download {} {}", head, sdo_object(f), expedited_value(f));
      case 2:
        return fmt::format("{} upload {}", head, sdo_object(f));
      case 0:
        return fmt::format("{} download segment{} toggle {}", head, (cs & 1) ? " (last)" : "",
                           (cs >> 4) & 1);
      case 3:
        return fmt::format("{} upload segment toggle {}", head, (cs >> 4) & 1);
      default:
        break;
    }
  } else {
    switch (ccs) {
      case 3:
        return fmt::format("{} download ok {}", head, sdo_object(f));
      case 2:
        return fmt::format("{} upload {} {}", head, sdo_object(f), expedited_value(f));
      case 1:
        return fmt::format("{} download segment ok toggle {}", head, (cs >> 4) & 1);
      case 0:
        return fmt::format("{} upload segment{} toggle {}", head, (cs & 1) ? " (last)" : "",
                           (cs >> 4) & 1);
      default:
        break;
    }
  }
  return fmt::format("{} command 0x{:02X}", head, cs);
}

std::string decode_emcy(const hal::CanFrame& f, co::NodeId node) {
  if (f.len != 8) return fmt::format("EMCY {} malformed ({} bytes)", node, f.len);
  const auto code = static_cast<std::uint16_t>(le(f, 0, 2));
  return fmt::format("EMCY {} 0x{:04X} {} (error register 0x{:02X})", node, code,
                     co::emcy_name(code), f.data[2]);
}

// PDOs by the layout the master configures: each mapped field in order.
std::string decode_pdo(const hal::CanFrame& f, bool rx, int number, co::NodeId node) {
  const co::PdoLayout& l = co::kMinimalCstLayout;
  const auto& channels = rx ? l.rpdo : l.tpdo;
  const int count = rx ? l.rpdo_count : l.tpdo_count;
  const std::string head = fmt::format("{}PDO{} {}", rx ? "R" : "T", number, node);
  for (int c = 0; c < count; ++c) {
    if (channels[c].number != number) continue;
    std::string out = head;
    int at = 0;
    for (int i = 0; i < channels[c].mapping.count; ++i) {
      const auto& e = channels[c].mapping.entries[i];
      const int bytes = e.bits / 8;
      if (at + bytes > f.len)
        return fmt::format("{} short ({} bytes, mapping needs more)", head, f.len);
      const std::uint32_t raw = le(f, at, bytes);
      at += bytes;
      if (e.object == co::od::kTargetTorque) {
        out += fmt::format(" target_torque={} per mille", static_cast<std::int16_t>(raw));
      } else if (e.object == co::od::kPositionActual) {
        out += fmt::format(" position={} counts", static_cast<std::int32_t>(raw));
      } else if (e.object == co::od::kStatusword) {
        out += fmt::format(
            " statusword=0x{:04X} ({})", raw,
            co::cia402::state_name(co::cia402::decode_state(static_cast<std::uint16_t>(raw))));
      } else if (e.object == co::od::kControlword) {
        out += fmt::format(" controlword=0x{:04X}", raw);
      } else {
        out += fmt::format(" 0x{:04X}:{:02X}=0x{:X}", e.object.index, e.object.sub, raw);
      }
    }
    return out;
  }
  return fmt::format("{} (not in the configured mapping) {}", head, hex_bytes(f));
}

std::string enum_text(const host::Message& m, const host::Signal& s, double v) {
  const auto u = static_cast<unsigned>(v);
  if (m.id == host::id::kCommand && s.name == "command") {
    return std::string(host::command_name(static_cast<host::Command>(u)));
  }
  if (m.id == host::id::kReply && s.name == "result")
    return std::string(host::refusal_name(static_cast<host::RefusalReason>(u)));
  if (m.id == host::id::kReply && s.name == "command_id") {
    const host::Message* c = host::find_message(u);
    return c ? std::string(c->name) : "unknown";
  }
  if (m.id == host::id::kStatusMode && s.name == "mode")
    return std::string(control::mode_name(static_cast<control::Mode>(u)));
  if (m.id == host::id::kStatusMode && s.name == "fault_code") {
    return u < control::kFaultCodeCount
               ? std::string(control::fault_name(static_cast<control::FaultCode>(u)))
               : "unknown";
  }
  return {};
}

std::string decode_host(const hal::CanFrame& f, const host::Message& m) {
  if (f.len != m.length)
    return fmt::format("{} malformed ({} bytes, expected {})", m.name, f.len, m.length);
  std::string out(m.name);
  for (const host::Signal& s : m.signals) {
    const double v = host::read_physical(f, s);
    out += fmt::format(" {}=", s.name);
    if (s.scale == 1.0 && !s.is_float) {
      out += fmt::format("{}", static_cast<long long>(v));
      if (m.id == host::id::kStatusMode && s.name == "drive_flags")
        out += fmt::format("(0x{:02X})", static_cast<unsigned>(v));
      const std::string e = enum_text(m, s, v);
      if (!e.empty()) out += fmt::format("({})", e);
    } else {
      out += fmt::format("{:.6g}", v);
      if (!s.unit.empty()) out += fmt::format(" {}", s.unit);
    }
  }
  if (const host::Signal* c = host::check_signal(m);
      c && f.data[c->start_byte] != host::frame_check(f.id, f.data.data(), c->start_byte))
    out += " (check byte wrong: the controller refuses it)";
  return out;
}

}  // namespace

std::string decode_frame(const hal::CanFrame& f) {
  if (f.extended) return fmt::format("extended frame {}", hex_bytes(f));
  if (f.rtr) return fmt::format("remote request 0x{:03X}", f.id);
  if (const host::Message* m = host::find_message(f.id)) return decode_host(f, *m);
  const std::uint32_t fc = f.id & 0x780;
  const auto node = static_cast<co::NodeId>(f.id & 0x7F);
  if (f.id == co::cob::kNmt) return decode_nmt(f);
  if (f.id == co::cob::kSync) return f.len ? fmt::format("SYNC counter {}", f.data[0]) : "SYNC";
  if (node == 0) return fmt::format("unknown 0x{:03X} {}", f.id, hex_bytes(f));
  switch (fc) {
    case 0x080:
      return decode_emcy(f, node);
    case 0x180:
      return decode_pdo(f, false, 1, node);
    case 0x280:
      return decode_pdo(f, false, 2, node);
    case 0x380:
      return decode_pdo(f, false, 3, node);
    case 0x480:
      return decode_pdo(f, false, 4, node);
    case 0x200:
      return decode_pdo(f, true, 1, node);
    case 0x300:
      return decode_pdo(f, true, 2, node);
    case 0x400:
      return decode_pdo(f, true, 3, node);
    case 0x500:
      return decode_pdo(f, true, 4, node);
    case 0x580:
      return decode_sdo(f, false, node);
    case 0x600:
      return decode_sdo(f, true, node);
    case 0x700:
      return f.len == 1 ? fmt::format("heartbeat {} {}", node, nmt_state_name(f.data[0]))
                        : fmt::format("heartbeat {} malformed ({} bytes)", node, f.len);
    default:
      break;
  }
  return fmt::format("unknown 0x{:03X} {}", f.id, hex_bytes(f));
}

}  // namespace hip::tools
