// sim/identify/fit.hpp: the fit of the base parameters (base_parameters.hpp) to measured motor
// torques, and the parameter set it stands for.
//
// The rows are the samples' regressor rows and torques low-passed to the excitation's band and
// decimated (band_limit.hpp, FitOptions::bandwidth_hz), unless the samples are not a time series.
// Weighted least squares (Gautier and Khalil's two passes): least squares first, then every
// axis's rows weighted by 1 / sigma_i, the RMS residual of that axis (the three drives' torque
// noise differs). Both passes carry a prior: each base parameter is pulled towards the nominal
// model's value with a standard deviation of 30 % of its scale (ridge rows appended), so that a
// combination the excitation barely moves stays near a physically meaningful value instead of
// taking up noise (without it the fit came out inconsistent in lockstep, with torque errors
// above those of the true parameters). The standard deviation of each estimate is sqrt of the
// diagonal of (Y_w^T Y_w + P)^-1, the posterior's, on unit-variance weighted rows. Friction is
// bounded: a viscous or Coulomb coefficient that comes out negative is fixed at zero and the rest
// refitted (an active set; friction columns are base columns of their own). The parameter set: a
// full phi that gives the fitted beta, nearest the nominal one in the parameter-scaled norm (phi =
// phi_0 + D (T D)^+ (beta - T phi_0)), so that what the data do not decide stays nominal; then made
// physically consistent by alternating projections between that affine set and the consistent one
// (every body's second moment of mass about O positive definite, rotor inertia positive, friction
// not negative; fit.cpp says why this is the condition when masses are unknown). Masses never enter
// these dynamics (every body turns about O): a body keeps its nominal mass unless its fitted
// moments need a larger one. The result is checked once more body by body (inertia about the centre
// of mass positive definite, triangle inequalities) and `inconsistency` names the first failure.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "firmware/model/parameters.hpp"
#include "sim/identify/base_parameters.hpp"
#include "sim/identify/regressor.hpp"

namespace hip::identify {

// One sample for the fit: the motor state and the measured motor-shaft torques (N m).
struct Sample {
  double t = 0;  // s
  MotorState x;
  Vec3d tau = Vec3d::Zero();
};

struct FitResult {
  Eigen::VectorXd beta, beta_std;          // base parameters and their standard deviations
  Vec3d sigma = Vec3d::Zero();             // N m, residual RMS per axis (the weights)
  ParamVector phi = ParamVector::Zero();   // of `parameters`
  model::Parameters<double> parameters{};  // identified set (payload folded into the platform)
  std::string inconsistency;               // empty: physically consistent; else what is not
  double condition = 0;                    // column-normalised condition of the base regressor
  std::size_t samples = 0;                 // fitted (band-limited and decimated, if so)
};

// Rows (one axis of one sample) whose link rate is below min_speed can be left out of the fit:
// near a reversal real friction is neither Coulomb's sign nor viscous (stiction, Stribeck; the
// simulated plant's tanh). Off by default: in lockstep leaving them out made the validation
// torque error worse, not better.
// bandwidth_hz > 0: the samples are a time series (evenly spaced) and the fit takes its rows and
// torques low-passed to that band and decimated to 2.5 samples per cut-off period
// (band_limit.hpp); the excitation (excitation.hpp, harmonics up to 0.5 Hz, and the products and
// switches of its terms) lies inside it, the closed loop's torque ripple above. 0: the samples'
// rows as they are (any set of states, no order). The two options exclude each other (the filter
// needs every sample).
struct FitOptions {
  double min_speed = 0.0;     // rad/s
  double bandwidth_hz = 4.0;  // Hz
};

// Throws std::invalid_argument when there are fewer rows than base parameters.
FitResult fit_parameters(const BaseParameters& b, const std::vector<Sample>& samples,
                         const model::Parameters<double>& nominal,
                         const FitOptions& o = FitOptions{});

// Motor torques the parameter vector predicts at each sample (the gear's direction from phi).
std::vector<Vec3d> predict(const ParamVector& phi, const KnownConstants& k,
                           const std::vector<Sample>& samples);

// RMS of the prediction error over all axes and samples, in percent of the largest measured
// |torque|; and per axis in N m.
struct TorqueError {
  double pct_of_peak = 0;
  double peak_Nm = 0;
  Vec3d rms_Nm = Vec3d::Zero();
};
TorqueError torque_error(const std::vector<Vec3d>& predicted, const std::vector<Sample>& samples);

// The parameter set phi stands for, starting from `nominal` for what phi does not hold (masses,
// the proximal links' inertia about their centres of mass: their axial part goes to the rotor,
// geometry, motor). Empty `why` when consistent.
model::Parameters<double> parameters_from(const ParamVector& phi,
                                          const model::Parameters<double>& nominal,
                                          std::string& why);

}  // namespace hip::identify
