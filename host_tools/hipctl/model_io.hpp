// host_tools/hipctl/model_io.hpp: the host-side glue between the model and files: parameter
// loading with hipctl's error convention, the trajectory table (CSV columns in SI units) and the
// PNG plots through host_tools/plot/plot_csv.py.
#pragma once

#include <string>
#include <vector>

#include "firmware/model/parameters.hpp"

namespace hip::tools {

struct TrajectoryRow {
  double t = 0;
  model::Vec3<double> q, theta, dtheta, ddtheta, tau, tau_motor;
};

struct TrajectoryTable {
  std::vector<TrajectoryRow> rows;
  model::Vec3<double> peak_abs_tau() const;
  model::Vec3<double> peak_abs_tau_motor() const;
  model::Vec3<double> peak_abs_dtheta() const;
};

// The default parameters when path is empty, else the TOML file (BadInput naming the problem).
model::Parameters<double> load_parameters_or_default(const std::string& path);

// Inverse dynamics along the paper's eq. 36 trajectory, every dt seconds for 8 s.
TrajectoryTable paper_inverse_dynamics(const model::Parameters<double>& p, double dt);
// The same along "paper" or a trajectory file (t,alpha,beta,gamma, as `hipctl run` takes).
TrajectoryTable trajectory_inverse_dynamics(const model::Parameters<double>& p,
                                            const std::string& which, double dt);

// Columns: t, alpha, beta, gamma, theta1..3, dtheta1..3, ddtheta1..3, tau1..3 (link side, the
// torques dual to theta), tau_motor1..3 (motor shaft, with rotor inertia, gear and friction).
void write_trajectory_csv(const TrajectoryTable& table, const std::string& path);

// Runs plot_csv.py; throws Failure if the plot could not be written.
void run_plot(const std::vector<std::string>& args);
void plot_trajectory(const std::string& csv, const std::string& png);

// Table 1 against the singularity-free reach, printed (text or JSON), optionally a PNG map.
void workspace_report(const std::string& png, bool json, int grid, double threshold);

}  // namespace hip::tools
