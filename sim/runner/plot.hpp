// sim/runner/plot.hpp: PNG plots of a runner's telemetry CSV through the project's one plotting
// tool, host_tools/plot/plot_csv.py, run with the Debian python (CMake's HIP_PYTHON, which has
// matplotlib) as hipctl does. The simulator writes CSV and calls it; it draws nothing itself.
#pragma once

#include <string>
#include <vector>

namespace hip::sim::runner {

// Runs plot_csv.py with `args`; throws std::runtime_error with one line if it fails.
void run_plot_tool(const std::vector<std::string>& args);

// One figure of a telemetry CSV (telemetry_log.hpp): motor angles, motor torques, platform
// orientation (desired and true) and the tracking error.
void plot_telemetry(const std::string& csv, const std::string& png, const std::string& title);

}  // namespace hip::sim::runner
