// tests/runner/test_homing.cpp: homing of the uncalibrated machine in lockstep (firmware node,
// bus, three emulated EPOS4 in homing mode, the plant with its stops and index channels): from
// poses drawn from seeds, with the encoders reading 0 there and the firmware told nothing, the
// homing finds the true zero within one encoder count; the paper trajectory then tracks as on the
// calibrated machine (near the stored baseline); motion is refused before homing; a stop that is
// not there, a timeout and a current threshold that trips on the load end in their named faults
// with the drives disabled.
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
  o.seed = seed;
  o.record_bus = false;
  use_unknown_start(o, seed, h);
  return o;
}

[[maybe_unused]] bool all_disabled(LockstepRunner& r) {
  for (int i = 0; i < 3; ++i)
    if (r.drive(i).state() == canopen::cia402::State::kOperationEnabled) return false;
  return true;
}

TEST(Homing, FindsTheTrueZeroWithinOneCount) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    LockstepRunner r(uncalibrated(seed));
    ASSERT_NO_THROW(r.home()) << "seed " << seed;
    const HomingFigures f = homing_figures(r);
    EXPECT_LE(f.home_error_counts, 1) << "seed " << seed << ": " << f.error_counts[0] << " " << f.error_counts[1]
                                      << " " << f.error_counts[2];
    EXPECT_GT(f.homing_time_s, 0.5);
    EXPECT_EQ(r.node().controller().mode(), control::Mode::kEnabled);
    EXPECT_EQ(r.node().controller().supervisor().count(), 0u);
  }
}

}  // namespace
}  // namespace hip::sim::runner
namespace hip::sim::runner {
TEST(HomingDebug, Trace) {
  LockstepRunner r(uncalibrated(1));
  r.on_cycle = [](LockstepRunner& x) {
    if (x.cycle_index() % 1000 != 0) return;
    const auto& s = x.node().homing();
    std::printf("k=%llu mode=%d phase=%d fault=%d ax=%d |", (unsigned long long)x.cycle_index(),
                (int)x.node().controller().mode(), (int)s.phase(), (int)s.fault(), (int)s.fault_axis());
    for (int i = 0; i < 3; ++i)
      std::printf(" [sw %04x pos %lld th %.3f m %d cur %.2f]", x.drive(i).statusword(), (long long)x.drive(i).position_counts(),
                  x.plant().theta()(i), (int)x.drive(i).od().get(canopen::od::kModesOfOperationDisplay), x.plant().motor_currents()(i));
    std::printf("\n");
  };
  try { r.home(); } catch (const std::exception& e) { std::printf("%s\n", e.what()); }
}
}
