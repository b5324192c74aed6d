// sim/runner/identify_run.hpp: dynamic identification end to end in lockstep (hip-sim
// --identify): a plant that differs from the controller's model in ways the identification is not
// told (plant_perturbation), an excitation run and its fit (sim/identify), a validation run on a
// different trajectory, and the paper trajectory with the identified parameters against the
// same run with plant and controller both at the defaults.
//
// What is recorded is what a bench recording holds: every cycle's link angles as the encoders
// count them (the plant's angle quantised to the encoder's counts) and the motor torque the
// drives report (k_t i, object 0x6077); rates and accelerations come from the fit's filter.
#pragma once

#include <cstdint>
#include <string>

#include "firmware/model/parameters.hpp"
#include "sim/identify/base_parameters.hpp"
#include "sim/identify/excitation.hpp"
#include "sim/identify/fit.hpp"
#include "sim/identify/recording.hpp"
#include "sim/runner/lockstep_runner.hpp"

namespace hip::sim::runner {

// The plant for a seed: every body's mass and inertia scaled by U(0.7, 1.3), its centre of mass
// moved by U(-5, 5) mm per axis, each rotor inertia scaled by U(0.7, 1.3); Coulomb friction
// doubled and viscous friction doubled (from 2e-4 N m s/rad where the model has none).
model::Parameters<double> plant_perturbation(const model::Parameters<double>& nominal,
                                             std::uint64_t seed);

struct IdentifyOptions {
  std::uint64_t perturbation_seed = 1;
  std::uint64_t lockstep_seed = 1;
  identify::ExcitationSearch excitation{};
  identify::ExcitationLimits limits{};
  double validation_period = 6.0;  // s, a random (not optimised) series of another period
  identify::FilterOptions filter{};
  identify::FitOptions fit{};
  // Periods every run (excitation, validation, paper) rests enabled before its command. The
  // closed loop at rest is not still (the PID hunts over the encoder's counts), so this moves
  // each run's start against that hunting and the heartbeats: the figures must not hinge on it.
  int rest_cycles = 0;
};

struct IdentifyResult {
  identify::BaseParameters base;
  identify::Excitation excitation;
  identify::FitResult fit;
  double regressor_condition = 0;  // of the planned excitation on the nominal model
  identify::TorqueError excitation_error, validation_error;
  // The plant's own parameters through the model on the excitation samples: what the recording
  // and the filter leave even with perfect parameters (the floor of excitation_error, and on
  // the validation samples of validation_error).
  identify::TorqueError excitation_error_true_parameters, validation_error_true_parameters;
  std::vector<identify::Sample> excitation_samples, validation_samples;
  std::vector<identify::Vec3d> excitation_predicted, validation_predicted;
  double fit_s = 0;                     // wall time of the fit alone
  double rms_error_deg_identified = 0;  // paper run: perturbed plant, identified parameters
  double rms_error_deg_default = 0;     // paper run: perturbed plant, default parameters
  double rms_error_deg_nominal = 0;     // paper run: plant and controller at the defaults
  // Paper run: perturbed plant, its own parameters as the model: what a perfect identification
  // would give (the plant's smooth friction and gear switch are beyond the model's form).
  double rms_error_deg_true = 0;
  model::Parameters<double> plant{};
};

// Throws LockstepStall if a run does not finish, std::runtime_error if a run faults.
IdentifyResult run_identify(const model::Parameters<double>& nominal, const IdentifyOptions& o);

// One table trajectory in lockstep, commanded after rest_cycles periods enabled at rest; the
// recording of its main phase.
identify::Recording record_table_run(const LockstepOptions& o, const std::string& table_text,
                                     int rest_cycles = 0);

}  // namespace hip::sim::runner
