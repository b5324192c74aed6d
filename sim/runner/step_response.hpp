// sim/runner/step_response.hpp: one motor's step response in lockstep, the measurement behind the
// tuning procedure (model/gain_bounds.hpp gives the gains a bandwidth implies). The closed loop is
// brought up and held; then the held pose jumps to the pose whose motor angles are the present
// ones with `amplitude` added to one motor (Controller::step_hold_to: that motor's setpoint steps,
// the other two hold theirs), and the plant's true motor angle (joint side, not the encoder's
// counts) is recorded every period for `duration` s.
//
// The figures (rise time, overshoot, settling, steady state) are control::step_metrics's
// (firmware/control/step_metrics.hpp, the same computation `hipctl step` makes on the bench),
// plus the other motors' largest excursion from their held angle (the coupling the feedforward
// and the other loops leave).
#pragma once

#include <string>
#include <vector>

#include "firmware/control/step_metrics.hpp"
#include "firmware/model/parameters.hpp"

namespace hip::sim::runner {

using control::StepMetrics;

struct StepResponse {
  int axis = 0;          // motor 1-3
  double amplitude = 0;  // rad, joint side
  double duration = 0;   // s recorded after the step
  StepMetrics metrics{};
  double other_axes_max_deviation = 0;  // rad
  int faults = 0;
  std::vector<double> t, y;  // the record
};

// Throws std::invalid_argument for an axis outside 1-3 or a step the controller refuses (one line).
StepResponse run_step_response(const model::Parameters<double>& params, int axis, double amplitude,
                               double duration);

// One JSON object with the figures (no record).
std::string step_response_json(const StepResponse& r);

}  // namespace hip::sim::runner
