// host_tools/hipctl/report_command.cpp: `hipctl report --out DIR`, the paper reproduced:
// motor angular velocities along eq. 36 (the paper's Figure 3) and driving torques (Figure 4)
// as CSV and PNG, and a table that sets our peak torque against the paper's 30.15 N*mm and
// explains the difference term by term (gravity, the paper's tau = J F form of eq. 34-35 against
// the consistent tau = J^T F, the motor side with rotor inertia).
#include <fmt/core.h>

#include <filesystem>
#include <string>

#include "firmware/control/trajectory_paper.hpp"
#include "firmware/model/dynamics.hpp"
#include "firmware/model/jacobian.hpp"
#include "firmware/model/kinematics.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/commands.hpp"
#include "host_tools/hipctl/model_io.hpp"

namespace hip::tools {
namespace {

constexpr double kPaperPeakTorque = 30.15e-3;  // N m, paper section 5

// Peak |tau| per motor along eq. 36 if the torques were formed as the paper prints eq. 34-35,
// tau = J (H qddot + C qdot + G), with our (exact) H, C and G.
model::Vec3<double> paper_form_peak(const model::Parameters<double>& p, const TrajectoryTable& t) {
  model::Vec3<double> peak = model::Vec3<double>::Zero();
  for (const auto& r : t.rows) {
    const auto s = control::paper_trajectory<double>(r.t);
    const auto d = model::qspace_dynamics(p, r.theta, r.q, s.qdot);
    const model::Vec3<double> f = d.H * s.qddot + d.C * s.qdot + d.G;
    const model::Vec3<double> tau = model::jacobians(r.theta, r.q).J * f;
    peak = peak.cwiseMax(tau.cwiseAbs());
  }
  return peak;
}

void print_row(const char* name, const model::Vec3<double>& v, const char* note) {
  fmt::print("  {:<34} {:>9.2f} {:>9.2f} {:>9.2f} {:>9.2f}   {}\n", name, v(0) * 1e3, v(1) * 1e3,
             v(2) * 1e3, v.maxCoeff() * 1e3, note);
}

void run_report(const std::string& out_dir, const std::string& params_path) {
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) throw BadInput(fmt::format("--out {}: {}", out_dir, ec.message()));
  const model::Parameters<double> p = load_parameters_or_default(params_path);
  model::Parameters<double> p_no_gravity = p;
  p_no_gravity.gravity.setZero();

  const TrajectoryTable full = paper_inverse_dynamics(p, 0.001);
  const TrajectoryTable no_gravity = paper_inverse_dynamics(p_no_gravity, 0.001);
  const std::string csv = out_dir + "/paper_trajectory.csv";
  const std::string csv_ng = out_dir + "/paper_trajectory_no_gravity.csv";
  write_trajectory_csv(full, csv);
  write_trajectory_csv(no_gravity, csv_ng);
  run_plot({csv, out_dir + "/paper_fig3_motor_speed.png", "--x", "t", "--xlabel", "t (s)",
            "--title", "Motor angular velocity along eq. 36 (paper Figure 3)", "--panel",
            "motor speed (rad/s)=dtheta1,dtheta2,dtheta3"});
  run_plot({csv, out_dir + "/paper_fig4_torque.png", "--x", "t", "--xlabel", "t (s)", "--title",
            "Driving torque along eq. 36 (paper Figure 4)", "--panel",
            "with gravity (N mm)=tau1,tau2,tau3", "--scale", "tau1=1000", "--scale", "tau2=1000",
            "--scale", "tau3=1000"});
  run_plot({csv_ng, out_dir + "/paper_fig4_torque_no_gravity.png", "--x", "t", "--xlabel", "t (s)",
            "--title", "Driving torque along eq. 36, gravity off", "--panel",
            "inertial only (N mm)=tau1,tau2,tau3", "--scale", "tau1=1000", "--scale", "tau2=1000",
            "--scale", "tau3=1000"});

  fmt::print("hipjoint paper report (eq. 36, 0..8 s, 1 ms steps; parameters: {})\n\n",
             params_path.empty() ? "the paper's mechanism, firmware/model/default_parameters.hpp"
                                 : params_path);
  const auto speed = full.peak_abs_dtheta();
  fmt::print(
      "Peak motor speed |dtheta| (rad/s): {:.3f} {:.3f} {:.3f}  (= {:.1f} r/min max; "
      "Table 1 allows 30 r/min)\n\n",
      speed(0), speed(1), speed(2), speed.maxCoeff() * 60.0 / (2.0 * M_PI));
  fmt::print("Peak driving torque |tau| (N*mm)       motor 1   motor 2   motor 3       max\n");
  print_row("paper (section 5, ADAMS + Matlab)", model::Vec3<double>::Constant(kPaperPeakTorque),
            "as printed: one value for all motors");
  print_row("ours, inertia only (gravity off)", no_gravity.peak_abs_tau(),
            "tau = J^T(H qdd + C qd): comparable to the paper");
  print_row("ours, with gravity (-z)", full.peak_abs_tau(), "the links' weight dominates");
  print_row("paper's form tau = J F, gravity off", paper_form_peak(p_no_gravity, no_gravity),
            "eq. 34-35 as printed (J, not J^T)");
  print_row("motor shaft, with gravity", full.peak_abs_tau_motor(),
            "adds rotor inertia and friction");
  const double ratio = no_gravity.peak_abs_tau().maxCoeff() / kPaperPeakTorque;
  fmt::print(
      "\nReading the table: with gravity off, our exact model's peak is {:.0f} % of the paper's "
      "30.15 N*mm.\nThe paper does not state the masses it gave ADAMS (\"the actual material of "
      "the physical\nprototype\"); ours are derived from the section-5 link dimensions in "
      "aluminium. With gravity\non (base z up), the links' own weight adds a torque the paper's "
      "figure does not show, so the\npaper's value is best read as the inertial part. The "
      "paper's eq. 34-35 form tau = J F is not\nthe virtual-work dual of qdot = J thetadot "
      "(that is tau = J^T F), which changes the peaks as shown.\n",
      ratio * 100.0);
  fmt::print("\n");
  workspace_report(out_dir + "/workspace_margin.png", false, 41, 0.1);
  fmt::print("\nwrote {}, {}, and PNG figures in {}\n", csv, csv_ng, out_dir);
}

}  // namespace

void add_report_command(CLI::App& app) {
  static std::string out_dir = "out", params;
  auto* cmd = app.add_subcommand("report", "the paper reproduced: Figures 3 and 4, peak torque");
  cmd->add_option("--out", out_dir, "output directory (default out/)");
  cmd->add_option("--params", params, "parameter file (TOML)");
  cmd->callback([] { run_report(out_dir, params); });
}

}  // namespace hip::tools
