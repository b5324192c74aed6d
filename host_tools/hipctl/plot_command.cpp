// host_tools/hipctl/plot_command.cpp: `hipctl plot DIR --png`: the telemetry a `record` wrote
// (DIR/telemetry.csv) as DIR/telemetry.png: platform pose q and tracking error in degrees,
// commanded motor torques, motor speeds (host_tools/plot/plot_csv.py through run_plot).
#include <fmt/core.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/commands.hpp"
#include "host_tools/hipctl/model_io.hpp"

namespace hip::tools {

namespace {

void run_plot_dir(const std::string& dir, bool png) {
  const std::string csv = dir + "/telemetry.csv";
  if (!std::filesystem::exists(csv))
    throw BadInput(
        fmt::format("{}: no telemetry.csv (write one with `hipctl record --out {}`)", dir, dir));
  if (!std::filesystem::is_regular_file(csv))
    throw BadInput(fmt::format("{}: not a regular file", csv));  // a FIFO never ends
  std::ifstream in(csv);
  std::string header, first;
  std::getline(in, header);
  if (!std::getline(in, first))
    throw BadInput(fmt::format("{}: no telemetry rows (was the controller sending status?)", csv));
  if (!png) throw BadInput("plot: --png is the only output (give --png)");
  const std::string out = dir + "/telemetry.png";
  constexpr const char* kDeg = "57.29577951308232";
  run_plot({csv,       out,
            "--x",     "t",
            "--title", "hipjoint telemetry: " + dir,
            "--panel", "pose q (deg)=alpha,beta,gamma",
            "--panel", "tracking error (deg)=tracking_error",
            "--panel", "motor torque (N m)=torque1,torque2,torque3",
            "--panel", "motor speed (deg/s)=dtheta1,dtheta2,dtheta3",
            "--scale", std::string("alpha=") + kDeg,
            "--scale", std::string("beta=") + kDeg,
            "--scale", std::string("gamma=") + kDeg,
            "--scale", std::string("tracking_error=") + kDeg,
            "--scale", std::string("dtheta1=") + kDeg,
            "--scale", std::string("dtheta2=") + kDeg,
            "--scale", std::string("dtheta3=") + kDeg});
  fmt::print("wrote {}\n", out);
}

}  // namespace

void add_plot_command(CLI::App& app) {
  struct Args {
    std::string dir;
    bool png = false;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand(
      "plot", "plot a recording (DIR from `record`): pose, tracking error, torques, speeds");
  cmd->add_option("DIR", a->dir, "directory written by `hipctl record`")->required();
  cmd->add_flag("--png", a->png, "write DIR/telemetry.png");
  cmd->footer("Exit codes: 0 ok, 1 the plot could not be written, 2 bad input (no recording).");
  cmd->callback([a] { run_plot_dir(a->dir, a->png); });
}

}  // namespace hip::tools
