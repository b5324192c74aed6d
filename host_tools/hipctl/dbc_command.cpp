// host_tools/hipctl/dbc_command.cpp: `hipctl dbc`, the host protocol (firmware/app/
// host_protocol.hpp) written as a Vector DBC file, so candump, cantools and SavvyCAN users can
// decode the controller's frames. host_tools/dbc/hipjoint.dbc is this output, kept in the
// repository; a test fails when the two differ, and tests/host_tools/check_dbc.py reads it with a
// strict parser (every stated range encodable, value tables equal to the firmware's names).
// Numbers are printed in their shortest round-trip form ({fmt}'s default for a double), so a
// factor or limit reads back as the very double of the table: a rounded limit (4294.97 for
// 4294.967295) would state a range the raw field cannot hold. Value tables (VAL_) come from the
// firmware's own enumerations and names: commands, jog frames, gains, refusal reasons, modes
// (mode_machine.hpp) and fault codes (fault_codes.hpp).
#include <fmt/core.h>

#include <string>
#include <string_view>

#include "firmware/app/host_protocol.hpp"
#include "firmware/control/fault_codes.hpp"
#include "firmware/control/mode_machine.hpp"
#include "host_tools/hipctl/commands.hpp"

namespace hip::tools {
namespace {

using namespace hip::app::host;

std::string node_name(Node n) { return n == Node::kHost ? "HOST" : "CONTROLLER"; }

// A value description as a DBC identifier-like word: spaces and punctuation become '_'.
std::string dbc_word(std::string_view name) {
  std::string w(name);
  for (char& c : w) {
    const bool keep =
        (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
    if (!keep) c = '_';
  }
  return w;
}

// "VAL_ id signal v "name" ... ;" for the values first..last.
template <typename NameOf>
std::string value_table(std::uint32_t id, std::string_view signal, int first, int last,
                        NameOf name_of) {
  std::string out = fmt::format("VAL_ {} {}", id, signal);
  for (int v = first; v <= last; ++v) out += fmt::format(" {} \"{}\"", v, dbc_word(name_of(v)));
  return out + " ;\n";
}

std::string dbc_text() {
  std::string out;
  out += fmt::format("VERSION \"hipjoint host protocol {}\"\n\n", kWireMapVersion);
  out += "NS_ :\n\tCM_\n\tVAL_\n\tSIG_VALTYPE_\n\nBS_:\n\nBU_: HOST CONTROLLER\n\n";
  for (const Message& m : kMessages) {
    const Node receiver = m.sender == Node::kHost ? Node::kController : Node::kHost;
    out += fmt::format("BO_ {} {}: {} {}\n", m.id, m.name, m.length, node_name(m.sender));
    for (const Signal& s : m.signals) {
      out += fmt::format(" SG_ {} : {}|{}@1{} ({},0) [{}|{}] \"{}\" {}\n", s.name, s.start_byte * 8,
                         s.bits, (s.is_signed || s.is_float) ? '-' : '+', s.scale, s.min, s.max,
                         s.unit, node_name(receiver));
    }
    out += "\n";
  }
  for (const Message& m : kMessages) {
    out += fmt::format("CM_ BO_ {} \"{}\";\n", m.id, m.comment);
  }
  for (const Message& m : kMessages) {
    for (const Signal& s : m.signals) {
      if (s.is_float) out += fmt::format("SIG_VALTYPE_ {} {} : 1;\n", m.id, s.name);
    }
  }
  out += value_table(id::kCommand, "command", 1, static_cast<int>(Command::kStep),
                     [](int v) { return command_name(static_cast<Command>(v)); });
  out += value_table(id::kGain, "gain", 0, static_cast<int>(Gain::kFeedforward), [](int v) {
    static constexpr std::string_view kNames[] = {"kp", "ki", "kd", "derivative_cutoff",
                                                  "feedforward"};
    return kNames[v];
  });
  out += value_table(id::kParamControl, "op", 1, static_cast<int>(ParamOp::kErase), [](int v) {
    static constexpr std::string_view kNames[] = {"", "upload_begin", "upload_commit", "read",
                                                  "erase"};
    return kNames[v];
  });
  out += value_table(id::kReply, "result", 0, static_cast<int>(RefusalReason::kJogStreamStopped),
                     [](int v) { return refusal_name(static_cast<RefusalReason>(v)); });
  out += value_table(id::kStatusMode, "mode", 0, static_cast<int>(control::Mode::kHoming),
                     [](int v) { return control::mode_name(static_cast<control::Mode>(v)); });
  out +=
      value_table(id::kStatusMode, "fault_code", 0, static_cast<int>(control::kFaultCodeCount) - 1,
                  [](int v) { return control::fault_name(static_cast<control::FaultCode>(v)); });
  out += value_table(id::kStatusDrives, "recovery", 0,
                     static_cast<int>(control::kFaultCodeCount) - 1, [](int v) {
                       return v == 0 ? std::string_view("none")
                                     : control::fault_name(static_cast<control::FaultCode>(v));
                     });
  out += value_table(id::kStatusDrives, "singularity", 0, 2, [](int v) {
    static constexpr std::string_view kNames[] = {"none", "type1_inverse", "type2_direct"};
    return kNames[v];
  });
  return out;
}

}  // namespace

void add_dbc_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("dbc", "print the host protocol as a DBC file");
  cmd->callback([] { fmt::print("{}", dbc_text()); });
}

}  // namespace hip::tools
