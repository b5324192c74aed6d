// host_tools/hipctl/main.cpp: entry point of the bench tool. Wires up the subcommand groups and
// turns errors into one line on stderr and a documented exit code (see cli_error.hpp).
#include <fmt/core.h>

#include <cstdio>
#include <exception>

#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/commands.hpp"

namespace hip::tools {
void add_version_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("version", "print the hipjoint version");
  cmd->callback([] { fmt::print("hipctl 0.1.0\n"); });
}
}  // namespace hip::tools

int main(int argc, char** argv) {
  using namespace hip::tools;
  CLI::App app{"hipctl: bench tool for the hipjoint controller, drives and simulator"};
  app.require_subcommand(1);
  app.footer(
      "Exit codes: 0 ok, 1 runtime failure (no answer from the controller or a drive, bus error, "
      "command refused, SDO abort), 2 bad input (usage, a malformed value or file, unknown bus, "
      "a pose out of the workspace).");
  app.set_help_all_flag("--help-all", "help for every subcommand");
  add_version_command(app);
  add_model_commands(app);
  add_report_command(app);
  add_dbc_command(app);
  add_workspace_command(app);
  add_size_command(app);
  add_identify_command(app);
  add_busload_command(app);
  add_can_commands(app);
  add_sdo_commands(app);
  add_config_commands(app);
  add_dump_command(app);
  add_record_command(app);
  add_capture_command(app);
  add_plot_command(app);
  add_status_command(app);
  add_drive_commands(app);
  add_motion_commands(app);
  add_jog_command(app);
  add_commission_command(app);
  add_params_command(app);
  add_home_command(app);
  add_gains_command(app);
  add_step_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    fmt::print(stderr, "hipctl: error: {}\n", e.what());
    return kExitBadInput;
  } catch (const BadInput& e) {
    fmt::print(stderr, "hipctl: error: {}\n", e.what());
    return kExitBadInput;
  } catch (const Failure& e) {
    fmt::print(stderr, "hipctl: error: {}\n", e.what());
    return kExitFailure;
  } catch (const std::exception& e) {
    fmt::print(stderr, "hipctl: error: {}\n", e.what());
    return kExitFailure;
  }
  return kExitOk;
}
