// sim/runner/paper_run.hpp: the closed-loop run on the paper trajectory (eq. 36, 8 s, after the
// controller's minimum-jerk approach from home) in lockstep, and its figures: the orientation
// tracking error between R(q_desired) and the plant's true R(q) (RMS and max over the eq. 36
// part, i.e. after the approach), peak motor torques, the measured worst cycle's bus load, the
// TPDOs missed at the collect deadline, the control stage's time per cycle and the real-time
// factor of the run. The same run with the feedforward switched off
// (PID alone, same gains) is what the feedforward is judged against.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "sim/runner/lockstep_runner.hpp"

namespace hip::sim::runner {

struct PaperRunResult {
  double rms_error_deg = 0;
  double max_error_deg = 0;
  std::array<double, 3> peak_torque_Nm{};       // motor shaft, k_t i (what the motors produced)
  std::array<double, 3> peak_link_torque_Nm{};  // the same times the gear ratio
  std::array<double, 3> peak_command_Nm{};      // motor shaft, commanded
  std::array<double, 3> peak_feedforward_Nm{};  // motor shaft, the computed-torque part alone
  // Bus load (firmware/canopen/bus_load.hpp defines the computed two, lockstep_runner.hpp the
  // measured one), percent of the period.
  double cyclic_worst_case_pct = 0;
  double with_host_traffic_pct = 0;
  double measured_worst_cycle_pct = 0;
  std::uint64_t tpdo_missed = 0;  // TPDOs not there by the collect deadline (all drives)
  double simulated_s = 0;
  double wall_s = 0;
  double real_time_factor = 0;
  // The control stage per cycle (LockstepRunner::control_stage_ns: wall time on this host), us.
  double control_stage_mean_us = 0, control_stage_p99_us = 0, control_stage_max_us = 0;
  std::uint64_t main_samples = 0;
  std::uint64_t faults = 0;  // supervisor faults latched during the run
  std::string first_fault;
};

// Runs bring-up, the paper trajectory to its end and returns the figures. `runner` keeps the
// logs. Throws LockstepStall if the motion cannot be started or does not finish.
// rest_cycles: periods the enabled controller rests before the command.
PaperRunResult run_paper(LockstepRunner& runner, int rest_cycles = 0);

// Lockstep options for a parameter set: the plant gets `plant`, the controller the default
// configuration of `model` (firmware/control/default_config.hpp) with feedforward on or off.
// bandwidth_hz > 0 / cutoff_ratio > 0 replace the default's PID bandwidth and derivative cutoff
// (as a multiple of the bandwidth) for gain studies.
LockstepOptions paper_options(const model::Parameters<double>& model,
                              const model::Parameters<double>& plant, bool feedforward,
                              double bandwidth_hz = 0, double cutoff_ratio = 0);

// Scales every body's mass and inertia (links, platform, payload) by `factor`.
model::Parameters<double> scale_masses(model::Parameters<double> p, double factor);

}  // namespace hip::sim::runner
