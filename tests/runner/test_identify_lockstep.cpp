// tests/runner/test_identify_lockstep.cpp: the identification's evidence in lockstep
// (sim/runner/identify_run.hpp): for several plant perturbations the identification is not told
// (masses and inertias +-30 %, centres of mass moved up to 5 mm, friction doubled), the
// identified model predicts the plant's motor torques on a validation trajectory it was not
// fitted on within 5 % RMS of the peak (the bound), and the paper trajectory with the
// identified parameters tracks better than with the defaults on the same plant and within 1.5 x
// of the run where plant and controller are both at the defaults (the criterion; it
// holds because the excitation spans the paper trajectory's reach and torque, excitation.hpp).
// The figures are asserted near their stored baselines per seed, so that a change that makes
// identification worse, or better without the baselines being reviewed, shows.
#include <gtest/gtest.h>

#include "firmware/model/default_parameters.hpp"
#include "sim/runner/identify_run.hpp"
#include "tests/common/baseline.hpp"

namespace {

using namespace hip::sim::runner;

class IdentifyLockstep : public ::testing::TestWithParam<std::uint64_t> {};

TEST_P(IdentifyLockstep, IdentifiedModelPredictsTheValidationRunAndTracksThePaperTrajectory) {
  IdentifyOptions o;
  o.perturbation_seed = GetParam();
  const IdentifyResult r = run_identify(hip::model::default_parameters<double>(), o);
  EXPECT_EQ(r.fit.inconsistency, "");
  EXPECT_LT(r.validation_error.pct_of_peak, 5.0);
  EXPECT_LT(r.rms_error_deg_identified, r.rms_error_deg_default);
  EXPECT_LT(r.rms_error_deg_identified, 1.5 * r.rms_error_deg_nominal);
  // Each figure near its baseline; one file per seed and figure (the seeds run in parallel).
  const std::string seed = std::to_string(GetParam());
  auto near = [&](const std::string& figure, const std::string& what, double measured,
                  double factor) {
    hip::test::expect_near_baseline("identify_seed" + seed + "_" + figure,
                                    "identify, perturbation seed " + seed + ": " + what, measured,
                                    factor);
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

INSTANTIATE_TEST_SUITE_P(Seeds, IdentifyLockstep, ::testing::Values(1u, 2u, 3u));

}  // namespace
