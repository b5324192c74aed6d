// host_tools/hipctl/commands.hpp: each group of subcommands registers itself on the CLI11 app.
// A registration adds the subcommand and a callback that does the work (and may throw
// BadInput / Failure from cli_error.hpp).
#pragma once

#include <CLI/CLI.hpp>

namespace hip::tools {

// Add one line here and one source file in CMakeLists.txt per group.
void add_version_command(CLI::App& app);
void add_model_commands(CLI::App& app);      // ik, fk, jacobian, torque
void add_report_command(CLI::App& app);      // report (the README's main job)
void add_dbc_command(CLI::App& app);         // dbc (the host protocol as a DBC file)
void add_workspace_command(CLI::App& app);   // workspace (Table 1 against the reach)
void add_size_command(CLI::App& app);        // size (motor sizing for a trajectory and payload)
void add_busload_command(CLI::App& app);     // busload (firmware/canopen/bus_load.hpp)
void add_can_commands(CLI::App& app);        // can send, can dump (can-utils syntax)
void add_sdo_commands(CLI::App& app);        // sdo read, sdo write (sdo_commands.cpp)
void add_config_commands(CLI::App& app);     // config dump, config restore (config_commands.cpp)
void add_dump_command(CLI::App& app);        // dump (decoding bus monitor, dump_command.cpp)
void add_capture_command(CLI::App& app);     // capture (every cycle, fetched from the controller)
void add_record_command(CLI::App& app);      // record (candump log + telemetry CSV)
void add_plot_command(CLI::App& app);        // plot DIR --png (a recording)
void add_status_command(CLI::App& app);      // status [--watch] (host protocol status frames)
void add_drive_commands(CLI::App& app);      // enable, disable, reset, estop
void add_motion_commands(CLI::App& app);     // move, run
void add_jog_command(CLI::App& app);         // jog --motor/--axis --velocity --for
void add_commission_command(CLI::App& app);  // commission (per-axis checks before the first enable)
void add_params_command(CLI::App& app);      // params upload, read, erase (params_command.cpp)
void add_identify_command(CLI::App& app);    // identify --recording (sim/identify's fit)
void add_home_command(CLI::App& app);        // home (the controller's homing, home_command.cpp)
void add_gains_command(CLI::App& app);       // gains get, gains set (gains_command.cpp)
void add_step_command(CLI::App& app);        // step (one motor's step response, step_command.cpp)

}  // namespace hip::tools
