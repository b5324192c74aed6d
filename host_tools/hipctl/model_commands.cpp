// host_tools/hipctl/model_commands.cpp: the mechanism calculators on the command line:
//   hipctl ik ALPHA BETA GAMMA      inverse kinematics (paper eq. 1-6)
//   hipctl fk T1 T2 T3              forward kinematics (Newton on eq. 6)
//   hipctl jacobian ALPHA BETA GAMMA  J with qdot = J thetadot (eq. 7)
//   hipctl torque --trajectory paper|FILE.csv --csv FILE   inverse dynamics along eq. 36 or a table
// Angles in radians unless --deg; --json for machine-readable output. A pose out of reach, a
// singular pose, a non-number or a missing file gives one line and exit code 2.
#include <fmt/core.h>
#include <fmt/ostream.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "firmware/control/trajectory_paper.hpp"
#include "firmware/model/default_parameters.hpp"
#include "firmware/model/dynamics.hpp"
#include "firmware/model/jacobian.hpp"
#include "firmware/model/kinematics.hpp"
#include "firmware/model/workspace.hpp"
#include "firmware/port/linux/cli_checks.hpp"
#include "hal/linux/text_file.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/commands.hpp"
#include "host_tools/hipctl/model_io.hpp"
#include "host_tools/hipctl/motor_sizing.hpp"
#include "host_tools/hipctl/parse.hpp"

namespace hip::tools {
namespace {

using model::Vec3;
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kSingularMargin = 1e-6;

Vec3<double> to_vec(const std::array<double, 3>& a, bool deg) {
  const double k = deg ? kDeg : 1.0;
  return Vec3<double>(a[0] * k, a[1] * k, a[2] * k);
}

std::string fmt_vec(const Vec3<double>& v, bool deg) {
  const double k = deg ? 1.0 / kDeg : 1.0;
  return fmt::format("{:.17g}, {:.17g}, {:.17g}", v(0) * k, v(1) * k, v(2) * k);
}

struct AngleArgs {
  std::vector<std::string> values;
  bool deg = false;
  bool json = false;
};

CLI::App* add_angle_command(CLI::App& app, const char* name, const char* help,
                            const char* value_names, AngleArgs& args) {
  auto* cmd = app.add_subcommand(name, help);
  cmd->add_option("values", args.values, value_names)->required()->expected(1, 3);
  cmd->add_flag("--deg", args.deg, "angles in degrees (input and output)");
  cmd->add_flag("--json", args.json, "machine-readable output");
  // Negative angles ("-0.3") are values, not options.
  cmd->allow_extras(false);
  cmd->positionals_at_end(false);
  return cmd;
}

Vec3<double> checked_ik(const Vec3<double>& q, bool deg) {
  const auto ik = model::inverse_kinematics(q);
  const double k = deg ? 1.0 / kDeg : 1.0;
  const std::string pose = fmt::format("pose q = ({:g}, {:g}, {:g}) {}", q(0) * k, q(1) * k,
                                       q(2) * k, deg ? "deg" : "rad");
  if (ik.status != model::KinStatus::kOk) {
    throw BadInput(
        fmt::format("{}: inverse kinematics is {}", pose, model::kin_status_name(ik.status)));
  }
  // Numerically solvable is not enough: at a margin this small the motor angles are
  // meaningless (J's entries exceed 1e6), so the pose counts as singular.
  const double margin = model::singularity_margin(q);
  if (margin < kSingularMargin) {
    throw BadInput(fmt::format("{}: singular (singularity margin {:.2g})", pose, margin));
  }
  return ik.theta;
}

void run_ik(const AngleArgs& a) {
  const Vec3<double> q = to_vec(parse_triple("ik: ALPHA BETA GAMMA", a.values), a.deg);
  const Vec3<double> theta = checked_ik(q, a.deg);
  if (a.json) {
    fmt::print("{{\"theta\": [{}]}}\n", fmt_vec(theta, a.deg));
  } else {
    fmt::print("theta = ({}) {}\n", fmt_vec(theta, a.deg), a.deg ? "deg" : "rad");
    if (!model::within_limits(q)) fmt::print("note: outside Table 1's ranges (hipctl workspace)\n");
    if (model::singularity_margin(q) < model::kDefaultMarginThreshold<double>) {
      fmt::print("note: inside the controller's singularity margin ({:.3f} < {:g})\n",
                 model::singularity_margin(q), model::kDefaultMarginThreshold<double>);
    }
  }
}

void run_fk(const AngleArgs& a, const std::vector<std::string>& guess) {
  const Vec3<double> theta = to_vec(parse_triple("fk: T1 T2 T3", a.values), a.deg);
  Vec3<double> q0 = Vec3<double>::Zero();
  if (!guess.empty()) q0 = to_vec(parse_triple("fk: --guess", guess), a.deg);
  const auto fk = model::forward_kinematics(theta, q0);
  if (fk.status != model::KinStatus::kOk) {
    throw BadInput(
        fmt::format("motor angles theta = ({}) {}: forward kinematics is {} after {} "
                    "iterations",
                    fmt_vec(theta, a.deg), a.deg ? "deg" : "rad", model::kin_status_name(fk.status),
                    fk.iterations));
  }
  if (a.json) {
    fmt::print("{{\"q\": [{}]}}\n", fmt_vec(fk.q, a.deg));
  } else {
    fmt::print("q = (alpha, beta, gamma) = ({}) {}\n", fmt_vec(fk.q, a.deg), a.deg ? "deg" : "rad");
  }
}

void run_jacobian(const AngleArgs& a) {
  const Vec3<double> q = to_vec(parse_triple("jacobian: ALPHA BETA GAMMA", a.values), a.deg);
  const Vec3<double> theta = checked_ik(q, a.deg);
  const auto jac = model::jacobians(theta, q);
  if (!jac.J.allFinite()) {
    throw BadInput(fmt::format("pose q = ({}): the Jacobian is singular here", fmt_vec(q, a.deg)));
  }
  if (a.json) {
    fmt::print("{{\"J\": [[{}], [{}], [{}]], \"a_margin\": {:.17g}, \"b_margin\": {:.17g}}}\n",
               fmt_vec(jac.J.row(0).transpose(), false), fmt_vec(jac.J.row(1).transpose(), false),
               fmt_vec(jac.J.row(2).transpose(), false), jac.a_margin, jac.b_margin);
  } else {
    fmt::print("J (qdot = J thetadot, dimensionless):\n");
    for (int r = 0; r < 3; ++r) {
      fmt::print("  [{:>12.6f} {:>12.6f} {:>12.6f}]\n", jac.J(r, 0), jac.J(r, 1), jac.J(r, 2));
    }
    fmt::print("singularity margins: A {:.4f}, B {:.4f} (1 = best, 0 = singular)\n", jac.a_margin,
               jac.b_margin);
  }
}

}  // namespace

TrajectoryTable trajectory_inverse_dynamics(const model::Parameters<double>& p,
                                            const std::string& which, double dt) {
  TrajectoryTable table;
  for (const QSample& s : sample_trajectory(which, dt)) {
    const auto ik = model::inverse_kinematics(s.q);
    if (ik.status != model::KinStatus::kOk) {
      throw Failure(fmt::format("{} trajectory at t = {} s: inverse kinematics is {}", which, s.t,
                                model::kin_status_name(ik.status)));
    }
    TrajectoryRow r;
    r.t = s.t;
    r.q = s.q;
    r.theta = ik.theta;
    r.dtheta = model::theta_rate(ik.theta, s.q, s.qdot);
    r.ddtheta = model::theta_accel(ik.theta, s.q, s.qdot, s.qddot);
    r.tau = model::link_torques(p, r.theta, s.q, r.dtheta, r.ddtheta);
    r.tau_motor = model::motor_torques(p, r.theta, s.q, r.dtheta, r.ddtheta);
    table.rows.push_back(r);
  }
  return table;
}

TrajectoryTable paper_inverse_dynamics(const model::Parameters<double>& p, double dt) {
  return trajectory_inverse_dynamics(p, "paper", dt);
}

void add_model_commands(CLI::App& app) {
  static AngleArgs ik_args, fk_args, jac_args;
  static std::vector<std::string> fk_guess;
  add_angle_command(app, "ik", "inverse kinematics: motor angles for a platform pose",
                    "ALPHA BETA GAMMA", ik_args)
      ->callback([] { run_ik(ik_args); });
  auto* fk = add_angle_command(app, "fk", "forward kinematics: platform pose for motor angles",
                               "T1 T2 T3", fk_args);
  fk->add_option("--guess", fk_guess, "starting pose ALPHA,BETA,GAMMA for Newton (default 0,0,0)")
      ->expected(1, 3);
  fk->callback([] { run_fk(fk_args, fk_guess); });
  add_angle_command(app, "jacobian", "Jacobian J (qdot = J thetadot) at a platform pose",
                    "ALPHA BETA GAMMA", jac_args)
      ->callback([] { run_jacobian(jac_args); });

  static std::string trajectory = "paper", csv, png, params;
  static double dt = 0.001;
  auto* torque =
      app.add_subcommand("torque", "inverse dynamics along a trajectory (motor torques)");
  torque->add_option("--trajectory", trajectory,
                     "paper (eq. 36, 8 s) or a CSV file t,alpha,beta,gamma (as run takes)");
  torque->add_option("--csv", csv, "write t, q, theta, dtheta, ddtheta, tau (SI) to FILE")
      ->required();
  torque->add_option("--png", png, "also plot motor speeds and torques to FILE");
  torque->add_option("--params", params, "parameter file (TOML); default: the paper's mechanism");
  torque->add_option("--dt", dt, "time step in s (default 0.001)")
      ->check(port::finite_in(1e-5, 0.1));
  torque->callback([] {
    // Output paths are checked before anything is computed, so a bad one costs nothing.
    if (const std::string e = hal::check_output_path(csv, "CSV file"); !e.empty())
      throw BadInput("--csv: " + e);
    if (!png.empty()) {
      if (const std::string e = hal::check_output_path(png, "PNG file"); !e.empty())
        throw BadInput("--png: " + e);
    }
    const auto p = load_parameters_or_default(params);
    const TrajectoryTable table = trajectory_inverse_dynamics(p, trajectory, dt);
    write_trajectory_csv(table, csv);
    if (!png.empty()) plot_trajectory(csv, png);
    const auto peak = table.peak_abs_tau();
    fmt::print("wrote {} rows to {}; peak |tau| = {:.3f}, {:.3f}, {:.3f} N*mm\n", table.rows.size(),
               csv, peak(0) * 1e3, peak(1) * 1e3, peak(2) * 1e3);
  });
}

}  // namespace hip::tools
