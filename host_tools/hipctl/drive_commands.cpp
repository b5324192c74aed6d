// host_tools/hipctl/drive_commands.cpp: `hipctl enable | disable | reset | estop`: one
// HostCommand each (enable, disable, fault reset, emergency stop), answered by the controller's
// ControllerReply; a refusal is printed by name (host_protocol.hpp RefusalReason, with the active
// fault) and exits 1. An accepted reset is checked against the status that follows it: a fault
// whose cause is still present latches again in the very cycle of the reset (the supervisor
// checks right after clearing), so "accepted" alone would say something untrue; then the fault
// is named and the exit code is 1.
#include <fmt/core.h>

#include <memory>
#include <string>

#include "firmware/port/linux/cli_checks.hpp"
#include "host_tools/hipctl/bus_arg.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/commands.hpp"
#include "host_tools/hipctl/host_client.hpp"

namespace hip::tools {

namespace {

void run_command(const std::string& spec, app::host::Command c, double timeout) {
  if (timeout <= 0) throw BadInput("--timeout: must be positive");
  HostClient client(open_bus_or_throw(spec), spec, timeout);
  const HostReplyInfo r = client.command(c);
  if (!r.accepted()) throw Failure(fmt::format("{}: {}", command_name(c), r.text()));
  if (c == app::host::Command::kFaultReset) {
    // Every status frame from here on was sent after the reply, so after the reset.
    const ControllerStatus& s = client.fresh_status();
    if (s.fault_code != 0)
      throw Failure(fmt::format(
          "{}: accepted, but {} latched again at once (axis {}, {} active): its cause is "
          "still present; mode {}",
          command_name(c), s.fault_name(), s.fault_axis, s.fault_count, s.mode_name()));
    fmt::print("{}: accepted; mode {}, no fault latched\n", command_name(c), s.mode_name());
    return;
  }
  fmt::print("{}: accepted\n", command_name(c));
}

void add_one(CLI::App& app, const char* name, const char* help, app::host::Command c) {
  struct Args {
    std::string bus = kDefaultBus;
    double timeout = 0.5;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand(name, help);
  cmd->add_option("--bus", a->bus, kBusHelp)->capture_default_str();
  cmd->add_option("--timeout", a->timeout, "seconds to wait for the controller's reply")
      ->capture_default_str()
      ->check(port::timeout_seconds());
  cmd->footer(
      "Exit codes: 0 accepted, 1 refused (reason printed) or no answer from the controller, 2 bad "
      "input.");
  cmd->callback([a, c] { run_command(a->bus, c, a->timeout); });
}

}  // namespace

void add_drive_commands(CLI::App& app) {
  using C = app::host::Command;
  add_one(app, "enable", "enable the drives (the controller holds the present pose)", C::kEnable);
  add_one(app, "disable", "disable the drives", C::kDisable);
  add_one(app, "reset", "reset latched faults", C::kFaultReset);
  add_one(app, "estop", "emergency stop: quick stop on every drive, latched until reset",
          C::kEmergencyStop);
}

}  // namespace hip::tools
