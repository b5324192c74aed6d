// sim/runner/paper_run.cpp: see paper_run.hpp.
#include "sim/runner/paper_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "firmware/control/default_config.hpp"
#include "firmware/model/mass_properties.hpp"

namespace hip::sim::runner {

model::Parameters<double> scale_masses(model::Parameters<double> p, double factor) {
  auto scale = [&](model::RigidBody<double>& b) { model::scale_mass(b, factor); };
  for (auto& b : p.proximal) scale(b);
  for (auto& b : p.distal) scale(b);
  scale(p.platform);
  scale(p.payload);
  return p;
}

LockstepOptions paper_options(const model::Parameters<double>& model,
                              const model::Parameters<double>& plant, bool feedforward,
                              double bandwidth_hz, double cutoff_ratio) {
  LockstepOptions o;
  o.plant_parameters = plant;
  // In the node's scalar (app::Real: double here, float in the MCU build's test_closed_loop_float).
  using R = app::Real;
  const model::Parameters<R> m = model::cast_parameters<R>(model);
  o.controller = bandwidth_hz > 0 ? control::default_controller_config<R>(m, R(bandwidth_hz))
                                  : control::default_controller_config<R>(m);
  if (cutoff_ratio > 0) {
    const R bw =
        bandwidth_hz > 0 ? R(bandwidth_hz) : o.controller.gains[0].derivative_cutoff_hz / R(6);
    for (auto& g : o.controller.gains) g.derivative_cutoff_hz = R(cutoff_ratio) * bw;
  }
  o.controller.feedforward = feedforward;
  return o;
}

PaperRunResult run_paper(LockstepRunner& runner, int rest_cycles) {
  using Clock = std::chrono::steady_clock;
  const auto wall0 = Clock::now();
  runner.bring_up();
  runner.run(rest_cycles);
  app::ControllerNode& node = runner.node();
  runner.host().command(control::CommandType::kRunPaper);
  runner.run_until([&] { return node.controller().mode() == control::Mode::kMoving; }, 200,
                   "the paper trajectory starting (motion validated and accepted)");
  runner.run_until([&] { return node.controller().mode() != control::Mode::kMoving; }, 30'000,
                   "the paper trajectory finishing");
  const double wall = std::chrono::duration<double>(Clock::now() - wall0).count();

  PaperRunResult r;
  double sum2 = 0;
  const auto& p = runner.plant().parameters();
  for (const TelemetryRow& row : runner.telemetry().rows()) {
    if (row.phase != static_cast<int>(control::MotionPhase::kMain)) continue;
    ++r.main_samples;
    sum2 += row.err_deg * row.err_deg;
    r.max_error_deg = std::max(r.max_error_deg, row.err_deg);
    for (std::size_t i = 0; i < 3; ++i) {
      r.peak_torque_Nm[i] = std::max(r.peak_torque_Nm[i], std::abs(row.taum[i]));
      r.peak_link_torque_Nm[i] =
          std::max(r.peak_link_torque_Nm[i], std::abs(row.taum[i]) * p.drive[i].gear_ratio);
      r.peak_command_Nm[i] = std::max(r.peak_command_Nm[i], std::abs(row.tau[i]));
      r.peak_feedforward_Nm[i] = std::max(r.peak_feedforward_Nm[i], std::abs(row.tauff[i]));
    }
  }
  if (r.main_samples) r.rms_error_deg = std::sqrt(sum2 / static_cast<double>(r.main_samples));
  r.cyclic_worst_case_pct = node.bus_load().worst_pct;
  r.with_host_traffic_pct = node.bus_load().with_host_pct;
  r.measured_worst_cycle_pct = 100.0 * runner.measured_worst_cycle();
  for (std::size_t i = 0; i < 3; ++i)
    r.tpdo_missed += runner.node().master().feedback(i).tpdo_missed;
  r.simulated_s = static_cast<double>(runner.now()) * 1e-9;
  r.wall_s = wall;
  r.real_time_factor = wall > 0 ? r.simulated_s / wall : 0;
  std::vector<std::int64_t> stage = runner.control_stage_ns();
  if (!stage.empty()) {
    double sum = 0;
    for (std::int64_t v : stage) sum += static_cast<double>(v);
    r.control_stage_mean_us = 1e-3 * sum / static_cast<double>(stage.size());
    const auto k = static_cast<std::ptrdiff_t>(0.99 * static_cast<double>(stage.size() - 1));
    std::nth_element(stage.begin(), stage.begin() + k, stage.end());
    r.control_stage_p99_us = 1e-3 * static_cast<double>(stage[static_cast<std::size_t>(k)]);
    r.control_stage_max_us =
        1e-3 * static_cast<double>(*std::max_element(stage.begin(), stage.end()));
  }
  const auto& sup = node.controller().supervisor();
  r.faults = sup.count();
  if (sup.count()) r.first_fault = std::string(control::fault_name(sup.fault(0).code));
  return r;
}

}  // namespace hip::sim::runner
