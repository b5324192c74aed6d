// tests/runner/test_identify_lockstep.cpp: the identification's evidence in lockstep
// (sim/runner/identify_run.hpp): for several plant perturbations the identification is not told
// (masses and inertias +-30 %, centres of mass moved up to 5 mm, friction doubled), the
// identified model predicts the plant's motor torques on a validation trajectory it was not
// fitted on within 5 % RMS of the peak (the bound), and the paper trajectory with the
// identified parameters tracks better than with the defaults on the same plant and within 1.5 x
// of the run where plant and controller are both at the defaults (the criterion; it
// holds because the excitation spans the paper trajectory's reach and torque, excitation.hpp).
// The figures are asserted near their stored baselines per seed, so that a change that makes
// identification worse, or better without the baselines being reviewed, shows. Seed 1 runs once
// more with every run started 15 periods later (IdentifyOptions::rest_cycles): the closed loop
// at rest hunts over the encoder's counts, so a later start records other torque ripple and
// tracks with another one, and the criteria must hold whatever the start's phase.
#include <gtest/gtest.h>

#include <ostream>

#include "firmware/model/default_parameters.hpp"
#include "sim/runner/identify_run.hpp"
#include "tests/common/baseline.hpp"

namespace {

using namespace hip::sim::runner;

struct Case {
  std::uint64_t seed;
  int rest_cycles;
};

// The name ctest shows after the test's ("# GetParam() = ...").
void PrintTo(const Case& c, std::ostream* os) {
  *os << "seed " << c.seed << ", rest " << c.rest_cycles << " cycles";
}

class IdentifyLockstep : public ::testing::TestWithParam<Case> {};

TEST_P(IdentifyLockstep, IdentifiedModelPredictsTheValidationRunAndTracksThePaperTrajectory) {
  IdentifyOptions o;
  o.perturbation_seed = GetParam().seed;
  o.rest_cycles = GetParam().rest_cycles;
  const IdentifyResult r = run_identify(hip::model::default_parameters<double>(), o);
  EXPECT_EQ(r.fit.inconsistency, "");
  EXPECT_LT(r.validation_error.pct_of_peak, 5.0);
  EXPECT_LT(r.rms_error_deg_identified, r.rms_error_deg_default);
  EXPECT_LT(r.rms_error_deg_identified, 1.5 * r.rms_error_deg_nominal);
  // Each figure near its baseline; one file per case and figure (the cases run in parallel).
  const std::string seed = std::to_string(GetParam().seed);
  const std::string rest = GetParam().rest_cycles ? std::to_string(GetParam().rest_cycles) : "";
  auto near = [&](const std::string& figure, const std::string& what, double measured,
                  double factor) {
    hip::test::expect_near_baseline(
        "identify_seed" + seed + (rest.empty() ? "" : "_rest" + rest) + "_" + figure,
        "identify, perturbation seed " + seed +
            (rest.empty() ? "" : ", " + rest + " cycles' rest") + ": " + what,
        measured, factor);
  };
  near("rms_deg", "paper trajectory RMS (deg) with the identified parameters",
       r.rms_error_deg_identified, 1.15);
  near("validation_pct", "validation torque error, % RMS of peak", r.validation_error.pct_of_peak,
       1.15);
  near("true_rms_deg", "paper trajectory RMS (deg) with the plant's own parameters as the model",
       r.rms_error_deg_true, 1.15);
  near("to_nominal", "paper tracking RMS, identified over plant-at-the-defaults",
       r.rms_error_deg_identified / r.rms_error_deg_nominal, 1.1);
  // The optimised excitation's conditioning, planned (on the nominal model) and at the recorded
  // samples.
  near("condition_planned",
       "column-normalised condition of the planned excitation's base regressor",
       r.regressor_condition, 1.1);
  near("condition_measured", "condition of the base regressor at the recorded samples",
       r.fit.condition, 1.1);
}

INSTANTIATE_TEST_SUITE_P(Seeds, IdentifyLockstep,
                         ::testing::Values(Case{1, 0}, Case{2, 0}, Case{3, 0}, Case{1, 15}),
                         [](const ::testing::TestParamInfo<Case>& i) {
                           return "seed" + std::to_string(i.param.seed) +
                                  (i.param.rest_cycles
                                       ? "_rest" + std::to_string(i.param.rest_cycles)
                                       : std::string());
                         });

}  // namespace
