// sim/runner/identify_run.cpp: see identify_run.hpp.
#include "sim/runner/identify_run.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include "firmware/model/mass_properties.hpp"
#include "sim/runner/paper_run.hpp"

namespace hip::sim::runner {

model::Parameters<double> plant_perturbation(const model::Parameters<double>& nominal,
                                             std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> factor(0.7, 1.3), shift(-0.005, 0.005);
  model::Parameters<double> p = nominal;
  auto body = [&](model::RigidBody<double>& b) {
    model::scale_mass(b, factor(rng));
    b.com += Eigen::Vector3d(shift(rng), shift(rng), shift(rng));
  };
  for (auto& b : p.proximal) body(b);
  for (auto& b : p.distal) body(b);
  body(p.platform);
  if (p.payload.mass > 0) body(p.payload);
  for (auto& d : p.drive) {
    d.rotor_inertia *= factor(rng);
    d.coulomb *= 2.0;
    d.viscous = 2.0 * (d.viscous > 0 ? d.viscous : 2e-4);
  }
  return p;
}

identify::Recording record_table_run(const LockstepOptions& o, const std::string& table_text,
                                     int rest_cycles) {
  LockstepRunner runner(o);
  runner.bring_up();
  runner.run(rest_cycles);
  const control::TableLoadResult loaded = runner.node().load_table(table_text);
  if (loaded.status != control::TableStatus::kOk)
    throw std::runtime_error(fmt::format("the excitation table is refused: {} at row {}",
                                         control::table_status_name(loaded.status), loaded.line));
  app::ControllerNode& node = runner.node();
  runner.host().command(control::CommandType::kRunTable);
  runner.run_until([&] { return node.controller().mode() == control::Mode::kMoving; }, 2000,
                   "the table trajectory starting (motion validated and accepted)");
  runner.run_until([&] { return node.controller().mode() != control::Mode::kMoving; }, 200'000,
                   "the table trajectory finishing");
  const auto& sup = node.controller().supervisor();
  if (sup.count())
    throw std::runtime_error(
        fmt::format("the table run faulted: {}", control::fault_name(sup.fault(0).code)));
  const model::Parameters<double>& plant = runner.plant().parameters();
  identify::Recording r;
  for (const TelemetryRow& row : runner.telemetry().rows()) {
    if (row.phase != static_cast<int>(control::MotionPhase::kMain)) continue;
    r.t.push_back(row.t);
    Eigen::Vector3d theta, tau;
    for (std::size_t i = 0; i < 3; ++i) {
      // The encoder's count of the link angle.
      const double per_rad =
          plant.encoder.counts_per_turn * plant.drive[i].gear_ratio / (2 * std::numbers::pi);
      theta(static_cast<int>(i)) = std::round(row.theta[i] * per_rad) / per_rad;
      tau(static_cast<int>(i)) = row.taum[i];
    }
    r.theta.push_back(theta);
    r.tau.push_back(tau);
  }
  return r;
}

IdentifyResult run_identify(const model::Parameters<double>& nominal, const IdentifyOptions& o) {
  using Clock = std::chrono::steady_clock;
  IdentifyResult res;
  res.plant = plant_perturbation(nominal, o.perturbation_seed);
  res.base = identify::find_base_parameters(nominal);
  res.excitation = identify::optimise_excitation(res.base, nominal, o.limits, o.excitation,
                                                 res.regressor_condition);

  LockstepOptions lo = paper_options(nominal, res.plant, true);
  lo.seed = o.lockstep_seed;
  lo.record_bus = false;
  const identify::Recording excitation =
      record_table_run(lo, identify::table_text(res.excitation, 0.01), o.rest_cycles);

  // The validation trajectory: a random series of another period, inside the same limits.
  identify::ExcitationSearch vs = o.excitation;
  vs.period = o.validation_period;
  vs.seed = o.excitation.seed + 1000;
  vs.candidates = 1;
  vs.refinements = 0;
  double validation_cond = 0;
  const identify::Excitation validation =
      identify::optimise_excitation(res.base, nominal, o.limits, vs, validation_cond);
  const identify::Recording val =
      record_table_run(lo, identify::table_text(validation, 0.01), o.rest_cycles);

  res.excitation_samples = identify::prepare_samples(excitation, o.filter);
  res.validation_samples = identify::prepare_samples(val, o.filter);
  const auto t0 = Clock::now();
  res.fit = identify::fit_parameters(res.base, res.excitation_samples, nominal, o.fit);
  res.fit_s = std::chrono::duration<double>(Clock::now() - t0).count();
  if (!res.fit.inconsistency.empty())
    throw std::runtime_error("the identified parameters are not physically consistent: " +
                             res.fit.inconsistency);
  res.excitation_predicted = identify::predict(res.fit.phi, res.base.known, res.excitation_samples);
  res.validation_predicted = identify::predict(res.fit.phi, res.base.known, res.validation_samples);
  res.excitation_error = identify::torque_error(res.excitation_predicted, res.excitation_samples);
  res.excitation_error_true_parameters =
      identify::torque_error(identify::predict(identify::parameter_vector(res.plant),
                                               res.base.known, res.excitation_samples),
                             res.excitation_samples);
  res.validation_error = identify::torque_error(res.validation_predicted, res.validation_samples);
  res.validation_error_true_parameters =
      identify::torque_error(identify::predict(identify::parameter_vector(res.plant),
                                               res.base.known, res.validation_samples),
                             res.validation_samples);

  // The gains stay the defaults' (derived from the nominal model; tuning them is a step of its
  // own): the runs differ only in the model the feedforward and the kinematics use.
  auto paper = [&](const model::Parameters<double>& model, const model::Parameters<double>& plant) {
    LockstepOptions po = paper_options(nominal, plant, true);
    po.controller.parameters = model::cast_parameters<app::Real>(model);
    po.seed = o.lockstep_seed;
    po.record_bus = false;
    LockstepRunner runner(po);
    const PaperRunResult r = run_paper(runner, o.rest_cycles);
    if (r.faults) throw std::runtime_error("the paper run faulted: " + r.first_fault);
    return r.rms_error_deg;
  };
  res.rms_error_deg_identified = paper(res.fit.parameters, res.plant);
  res.rms_error_deg_default = paper(nominal, res.plant);
  res.rms_error_deg_nominal = paper(nominal, nominal);
  res.rms_error_deg_true = paper(res.plant, res.plant);
  return res;
}

}  // namespace hip::sim::runner
