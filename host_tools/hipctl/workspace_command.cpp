// host_tools/hipctl/workspace_command.cpp: `hipctl workspace`, Table 1's ranges of motion set
// against what the mechanism reaches without crossing a singularity (firmware/model/
// workspace_map.hpp: reach per motion by continuation from home, and the connected fraction of
// Table 1's box), with a PNG map of the singularity margin over flexion/extension x
// abduction/adduction.
#include <fmt/core.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <string>

#include "firmware/model/workspace.hpp"
#include "firmware/model/workspace_map.hpp"
#include "firmware/port/linux/cli_checks.hpp"
#include "hal/linux/text_file.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/commands.hpp"
#include "host_tools/hipctl/model_io.hpp"

namespace hip::tools {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

void write_margin_map(const std::string& png, double threshold, double alpha) {
  const model::WorkspaceLimits<double> l;
  const std::string csv = png + ".csv";
  {
    std::ofstream out(csv);
    if (!out) throw BadInput(fmt::format("cannot write {}", csv));
    out << "beta_deg,gamma_deg,margin\n";
    const int n = 121;
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        const double b = -150.0 + 210.0 * i / (n - 1);  // covers flexion 130 .. extension 45
        const double g = -90.0 + 150.0 * j / (n - 1);   // covers abduction 60 .. adduction 45
        const model::Vec3<double> q(alpha, b / kRadToDeg, g / kRadToDeg);
        out << fmt::format("{:.4f},{:.4f},{:.6f}\n", b, g, model::singularity_margin(q));
      }
    }
  }
  run_plot({csv, png, "--heatmap", "beta_deg,gamma_deg,margin", "--contour",
            fmt::format("{}", threshold),
            fmt::format("--box={},{},{},{}", l.beta_min * kRadToDeg, l.beta_max * kRadToDeg,
                        l.gamma_min * kRadToDeg, l.gamma_max * kRadToDeg),
            "--xlabel", "beta (deg): flexion < 0 < extension", "--ylabel",
            "gamma (deg): abduction < 0 < adduction", "--title",
            fmt::format("Singularity margin at alpha = {:.0f} deg; dashed: Table 1, red: margin "
                        "threshold",
                        alpha * kRadToDeg)});
  std::remove(csv.c_str());
}

}  // namespace

void workspace_report(const std::string& png, bool json, int grid, double threshold) {
  // Checked before the map is computed (the plot tool would otherwise fail after the work).
  if (!png.empty())
    if (const std::string e = hal::check_output_path(png, "PNG file"); !e.empty())
      throw BadInput("--png: " + e);
  const model::WorkspaceReport r =
      model::compute_workspace(model::WorkspaceLimits<double>{}, threshold, grid);
  if (json) {
    fmt::print(
        "{{\"threshold\": {}, \"grid_points\": {}, \"box_fraction\": {:.6f}, "
        "\"table1_fully_reachable\": {}, \"motions\": [",
        r.threshold, r.grid_points, r.box_fraction, r.table1_fully_reachable());
    for (std::size_t i = 0; i < r.motions.size(); ++i) {
      const auto& m = r.motions[i];
      fmt::print(
          "{}{{\"name\": \"{}\", \"claimed_deg\": {:.3f}, \"reachable_deg\": {:.3f}, "
          "\"fraction\": {:.4f}}}",
          i ? ", " : "", m.name, m.claimed * kRadToDeg, m.reachable * kRadToDeg, m.fraction);
    }
    fmt::print("]}}\n");
  } else {
    fmt::print(
        "Workspace: Table 1 against the singularity-free reach (margin >= {:g}, right hip)\n",
        r.threshold);
    fmt::print("  {:<18} {:>4} {:>12} {:>14} {:>9}\n", "motion", "q", "Table 1 deg",
               "reachable deg", "verdict");
    for (const auto& m : r.motions) {
      const char* axis = m.axis == 0 ? "alpha" : (m.axis == 1 ? "beta" : "gamma");
      fmt::print("  {:<18} {:>5} {:>11.1f} {:>14.1f} {:>9}\n", m.name, axis, m.claimed * kRadToDeg,
                 m.reachable * kRadToDeg, m.fraction >= 1.0 ? "ok" : "SHORT");
    }
    fmt::print("  Table 1's box (all three together, {}^3 grid): {:.1f} % reachable from home\n",
               r.grid_points, r.box_fraction * 100.0);
    fmt::print(
        "  connected region: alpha {:.1f}..{:.1f}, beta {:.1f}..{:.1f}, gamma {:.1f}..{:.1f} "
        "deg\n",
        r.region_min(0) * kRadToDeg, r.region_max(0) * kRadToDeg, r.region_min(1) * kRadToDeg,
        r.region_max(1) * kRadToDeg, r.region_min(2) * kRadToDeg, r.region_max(2) * kRadToDeg);
    if (r.table1_fully_reachable()) {
      fmt::print(
          "  verdict: the mechanism reaches all of Table 1 without crossing a singularity\n");
    } else {
      fmt::print(
          "  verdict: Table 1 claims more than the mechanism can do without crossing a "
          "singularity (rows marked SHORT)\n");
    }
  }
  if (!png.empty()) write_margin_map(png, threshold, 0.0);
}

void add_workspace_command(CLI::App& app) {
  static std::string png;
  static bool json = false;
  static int grid = 41;
  static double threshold = model::kDefaultMarginThreshold<double>;
  auto* cmd =
      app.add_subcommand("workspace", "Table 1's ranges against the singularity-free reach");
  cmd->add_option("--png", png, "write a map of the singularity margin to FILE");
  cmd->add_flag("--json", json, "machine-readable output");
  cmd->add_option("--grid", grid, "grid points per axis for the box fraction (default 41)")
      ->check(CLI::Range(3, 201));
  cmd->add_option("--threshold", threshold, "singularity margin threshold (default 0.1)")
      ->check(port::finite_in(1e-6, 0.99));
  cmd->callback([] { workspace_report(png, json, grid, threshold); });
}

}  // namespace hip::tools
