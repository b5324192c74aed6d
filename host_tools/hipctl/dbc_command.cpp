// host_tools/hipctl/dbc_command.cpp: `hipctl dbc`, the host protocol (firmware/app/
// host_protocol.hpp) written as a Vector DBC file, so candump, cantools and SavvyCAN users can
// decode the controller's frames. host_tools/dbc/hipjoint.dbc is this output, kept in the
// repository; a test fails when the two differ.
#include <string>

#include <fmt/core.h>

#include "firmware/app/host_protocol.hpp"
#include "host_tools/hipctl/commands.hpp"

namespace hip::tools {
namespace {

using namespace hip::app::host;

std::string node_name(Node n) { return n == Node::kHost ? "HOST" : "CONTROLLER"; }

std::string dbc_text() {
  std::string out;
  out += "VERSION \"hipjoint host protocol 1\"\n\n";
  out += "NS_ :\n\tCM_\n\tVAL_\n\tSIG_VALTYPE_\n\nBS_:\n\nBU_: HOST CONTROLLER\n\n";
  for (const Message& m : kMessages) {
    const Node receiver = m.sender == Node::kHost ? Node::kController : Node::kHost;
    out += fmt::format("BO_ {} {}: {} {}\n", m.id, m.name, m.length, node_name(m.sender));
    for (const Signal& s : m.signals) {
      out += fmt::format(" SG_ {} : {}|{}@1{} ({:g},0) [{:g}|{:g}] \"{}\" {}\n", s.name,
                         s.start_byte * 8, s.bits, (s.is_signed || s.is_float) ? '-' : '+',
                         s.scale, s.min, s.max, s.unit, node_name(receiver));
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
  out += fmt::format(
      "VAL_ {} command 1 \"enable\" 2 \"disable\" 3 \"fault_reset\" 4 \"emergency_stop\" "
      "5 \"hold\" 6 \"run_trajectory\" ;\n",
      id::kCommand);
  out += fmt::format("VAL_ {} frame 0 \"motor\" 1 \"axis\" ;\n", id::kJog);
  out += fmt::format("VAL_ {} gain 0 \"kp\" 1 \"ki\" 2 \"kd\" 3 \"derivative_cutoff\" "
                     "4 \"feedforward\" ;\n",
                     id::kGain);
  out += fmt::format("VAL_ {} result", id::kReply);
  for (int r = 0; r <= static_cast<int>(RefusalReason::kBusy); ++r) {
    std::string name(refusal_name(static_cast<RefusalReason>(r)));
    for (char& c : name) c = (c == ' ' || c == ':' || c == ',') ? '_' : c;
    out += fmt::format(" {} \"{}\"", r, name);
  }
  out += " ;\n";
  return out;
}

}  // namespace

void add_dbc_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("dbc", "print the host protocol as a DBC file");
  cmd->callback([] { fmt::print("{}", dbc_text()); });
}

}  // namespace hip::tools
