// sim/runner/step_response.hpp: one motor's step response in lockstep, the measurement behind the
// tuning procedure (model/gain_bounds.hpp gives the gains a bandwidth implies). The closed loop is
// brought up and held; then the held pose jumps to the pose whose motor angles are the present
// ones with `amplitude` added to one motor (Controller::step_hold_to: that motor's setpoint steps,
// the other two hold theirs), and the plant's true motor angle (joint side, not the encoder's
// counts) is recorded every period for `duration` s.
//
// Figures, against the commanded step A (y = theta - theta_before):
//   rise time       10 % to 90 % of A, first crossings
//   overshoot       (max y - A) / A in percent (0 if y never passes A)
//   settling time   after the step, the last time |y - A| > the band: 2 % of |A| or one encoder
//                   count, whichever is larger (the loop holds to a count, not finer; settled:
//                   inside the band for at least the last 10 % of the record)
//   steady state    A - mean of y over the last 10 % of the record
//   the other motors' largest excursion from their held angle (the coupling the feedforward and
//   the other loops leave)
#pragma once

#include <string>
#include <vector>

#include "firmware/model/parameters.hpp"

namespace hip::sim::runner {

struct StepMetrics {
  double rise_time_s = 0;
  double overshoot_pct = 0;
  double settling_time_s = 0;
  bool settled = false;
  double steady_state_error = 0;  // rad, commanded minus final
};

// The figures of a response y(t) (t from the step) to a step of `amplitude` (see the header).
// `min_band`: the settling band's floor (rad; one encoder count).
StepMetrics step_metrics(const std::vector<double>& t, const std::vector<double>& y,
                         double amplitude, double min_band = 0);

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
