// sim/identify/report.hpp: what an identification hands a person: the fitted base parameters
// with their standard deviations (text), and the measured against predicted torques of a run
// (CSV, columns t, tau1..3 measured, pred1..3 predicted, N m at the motor shafts) for the plot.
#pragma once

#include <string>
#include <vector>

#include "sim/identify/base_parameters.hpp"
#include "sim/identify/fit.hpp"

namespace hip::identify {

struct RunError {
  std::string name;  // "excitation", "validation"
  TorqueError error;
};

std::string fit_report(const BaseParameters& b, const FitResult& f,
                       const std::vector<RunError>& runs);

std::string torque_csv(const std::vector<Sample>& samples, const std::vector<Vec3d>& predicted);

}  // namespace hip::identify
