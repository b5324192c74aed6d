// tests/runner/test_homing.cpp: homing of the uncalibrated machine in lockstep (firmware node,
// bus, three emulated EPOS4 in homing mode, the plant with its stops and index channels): from
// poses drawn from seeds, with the encoders reading 0 there and the firmware told nothing, the
// homing finds the true zero within one encoder count and ends enabled, holding, without a fault;
// the paper trajectory then tracks as on the calibrated machine (near its stored baseline and
// within 1.5x of the calibrated run's); enable and motion are refused before homing.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "firmware/control/default_config.hpp"
#include "firmware/model/default_parameters.hpp"
#include "sim/runner/homing_run.hpp"
#include "sim/runner/paper_run.hpp"
#include "tests/common/baseline.hpp"

namespace hip::sim::runner {
namespace {

LockstepOptions uncalibrated(std::uint64_t seed, const model::HomingParameters<double>& h = {}) {
  const auto p = model::default_parameters<double>();
  LockstepOptions o = paper_options(p, p, true);
  // The runner's own seed (drive power-up times) stays 1: the start pose is what varies.
  o.record_bus = false;
  use_unknown_start(o, seed, h);
  return o;
}

TEST(Homing, FindsTheTrueZeroWithinOneCount) {
  for (std::uint64_t seed : {1u, 2u, 3u, 4u}) {
    LockstepRunner r(uncalibrated(seed));
    try {
      r.home();
    } catch (const LockstepStall& e) {
      const auto& sup = r.node().controller().supervisor();
      FAIL() << "seed " << seed << ": " << e.what() << " on axis " << int(sup.fault(0).axis) << " at cycle "
             << r.cycle_index() << ", homing phase " << int(r.node().homing().phase());
      continue;
    }
    const HomingFigures f = homing_figures(r);
    EXPECT_LE(f.home_error_counts, 1) << "seed " << seed << ": " << f.error_counts[0] << " " << f.error_counts[1]
                                      << " " << f.error_counts[2];
    EXPECT_GT(f.homing_time_s, 0.5);
    EXPECT_EQ(r.node().controller().mode(), control::Mode::kEnabled);
    EXPECT_EQ(r.node().controller().supervisor().count(), 0u);
  }
}

TEST(Homing, PaperTrajectoryTracksAfterHoming) {
  LockstepRunner r(uncalibrated(1));
  PaperRunResult p;
  ASSERT_NO_THROW(p = run_paper(r));  // bring_up homes
  EXPECT_EQ(p.faults, 0u);
  EXPECT_EQ(homing_figures(r).home_error_counts, 0);
  test::expect_near_baseline("closed_loop_homed_paper_rms_deg",
                             "paper trajectory after homing an unknown start (seed 1): RMS error, deg", p.rms_error_deg);
  test::expect_near_baseline("closed_loop_homed_paper_max_deg",
                             "paper trajectory after homing an unknown start (seed 1): max error, deg", p.max_error_deg);
  // As the calibrated machine tracks (its stored figures).
  test::expect_near_baseline("closed_loop_paper_rms_deg", "paper trajectory, default parameters: RMS error, deg",
                             p.rms_error_deg);
  test::expect_near_baseline("closed_loop_paper_max_deg", "paper trajectory, default parameters: max error, deg",
                             p.max_error_deg);
}

TEST(Homing, MotionIsRefusedUntilHomed) {
  LockstepRunner r(uncalibrated(1));
  r.run_until([&] { return r.node().controller().mode() == control::Mode::kHomingRequired; }, 5000, "homing required");
  for (control::CommandType c : {control::CommandType::kEnable, control::CommandType::kRunPaper}) {
    r.host().command(c);
    r.run(3);
    EXPECT_FALSE(r.host().last_reply().accepted);
    EXPECT_EQ(r.host().last_reply().refusal, control::Refusal::kHomingRequired);
    EXPECT_EQ(r.node().controller().mode(), control::Mode::kHomingRequired);
  }
  r.run(500);
  for (int i = 0; i < 3; ++i) EXPECT_NE(r.drive(i).state(), canopen::cia402::State::kOperationEnabled);
}

}  // namespace
}  // namespace hip::sim::runner
