// sim/runner/step_response.cpp: see step_response.hpp.
#include "sim/runner/step_response.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "firmware/control/default_config.hpp"
#include "firmware/control/hold_step.hpp"
#include "sim/runner/lockstep_runner.hpp"

namespace hip::sim::runner {

StepResponse run_step_response(const model::Parameters<double>& params, int axis, double amplitude,
                               double duration) {
  if (axis < 1 || axis > 3)
    throw std::invalid_argument(fmt::format("--step-response: motor {} is not 1, 2 or 3", axis));
  if (!(std::abs(amplitude) > 0 && std::abs(amplitude) <= control::kMaxHoldStep))
    throw std::invalid_argument(fmt::format("--amplitude: {} rad is not within 0 < |A| <= {} rad",
                                            amplitude, control::kMaxHoldStep));
  if (!(duration >= 0.1 && duration <= 10))
    throw std::invalid_argument(
        fmt::format("--step-duration: {} s is not within 0.1..10 s", duration));
  LockstepOptions o;
  o.plant_parameters = params;
  o.controller =
      control::default_controller_config<app::Real>(model::cast_parameters<app::Real>(params));
  o.record_bus = false;
  o.record_telemetry = false;
  LockstepRunner runner(o);
  runner.bring_up();
  runner.run(300);  // the hold settles after the enable
  const std::size_t i = static_cast<std::size_t>(axis - 1);
  model::Vec3<app::Real> target;
  for (int j = 0; j < 3; ++j)
    target(j) = static_cast<app::Real>(runner.node().controller().desired().q(j));
  // The held motor angles, then motor `axis` stepped: the held pose's IK plus the step.
  const auto step = control::hold_step_target(target, axis, static_cast<app::Real>(amplitude));
  const Eigen::Vector3d held = model::inverse_kinematics(target).theta.template cast<double>();
  const control::Refusal why = step.refusal != control::Refusal::kNone
                                   ? step.refusal
                                   : runner.node().step_hold_to(step.theta);
  if (why != control::Refusal::kNone)
    throw std::invalid_argument(
        fmt::format("step response: the controller refuses the step of motor {} by {} rad ({})",
                    axis, amplitude, control::refusal_name(why)));
  StepResponse r;
  r.axis = axis;
  r.amplitude = amplitude;
  r.duration = duration;
  const int cycles = static_cast<int>(std::lround(duration * 1e9 / static_cast<double>(o.period)));
  for (int k = 0; k < cycles; ++k) {
    runner.cycle();
    const Eigen::Vector3d th = runner.plant().theta();
    r.t.push_back(static_cast<double>(k + 1) * static_cast<double>(o.period) * 1e-9);
    r.y.push_back(th(static_cast<int>(i)) - held(static_cast<int>(i)));
    for (int j = 0; j < 3; ++j)
      if (j != static_cast<int>(i))
        r.other_axes_max_deviation =
            std::max(r.other_axes_max_deviation, std::abs(th(j) - held(j)));
  }
  r.faults = runner.node().controller().supervisor().count();
  const double count = 2 * M_PI / (params.encoder.counts_per_turn * params.drive[i].gear_ratio);
  r.metrics = control::step_metrics(r.t, r.y, amplitude, count);
  return r;
}

std::string step_response_json(const StepResponse& r) {
  const StepMetrics& m = r.metrics;
  return fmt::format(
      "{{\"motor\": {}, \"amplitude_rad\": {:.6g}, \"duration_s\": {:.6g}, \"rise_time_s\": "
      "{:.6g}, "
      "\"overshoot_pct\": {:.6g}, \"settling_time_s\": {:.6g}, \"settled\": {}, "
      "\"steady_state_error_rad\": {:.6g}, "
      "\"other_motors_max_deviation_rad\": {:.6g}, \"faults\": {}}}",
      r.axis, r.amplitude, r.duration, m.rise_time_s, m.overshoot_pct, m.settling_time_s,
      m.settled ? "true" : "false", m.steady_state_error, r.other_axes_max_deviation, r.faults);
}

}  // namespace hip::sim::runner
