// tests/runner/test_unpowered_fall.cpp: a joint that falls while its drives are unpowered is not
// an overspeed fault (firmware/control/supervisor.hpp: overspeed is a powered drive's fault) but
// is reported: the controller's unpowered_motion bits, the node's StatusDrives frame. In lockstep
// with gravity and the default (direct-drive) parameters, the user disables the drives at a tilted
// pose (no brake; the leg payload's gearhead slows its fall below the speed limit): the
// joint falls faster than the speed limit, nothing latches, the status names the motors that
// fell, and the next enable clears it. (Overspeed of a powered drive, Quick stop active included:
// tests/control/test_supervisor.cpp.)
#include <gtest/gtest.h>

#include <cstdio>

#include "firmware/canopen/cia402.hpp"
#include "firmware/model/default_parameters.hpp"
#include "sim/runner/lockstep_runner.hpp"
#include "sim/runner/paper_run.hpp"

namespace hip::sim::runner {
namespace {

using control::CommandType;
using control::Mode;

LockstepOptions tilted() {
  const auto p = model::default_parameters<double>();
  LockstepOptions o = paper_options(p, p, true);
  o.q0 = Eigen::Vector3d(0.15, 0.25, 0.1);
  o.record_bus = false;
  o.record_telemetry = false;
  return o;
}

double peak_rate(LockstepRunner& r, int cycles) {
  double peak = 0;
  for (int k = 0; k < cycles; ++k) {
    r.cycle();
    for (double v : r.node().output().telemetry.thetadot) peak = std::max(peak, std::abs(v));
  }
  return peak;
}

TEST(RunnerUnpoweredFall, AFallWhileDisabledIsReportedNotLatched) {
  LockstepRunner r(tilted());
  r.bring_up();
  ASSERT_EQ(r.node().controller().mode(), Mode::kEnabled);
  r.host().command(CommandType::kDisable);
  const double peak = peak_rate(r, 1000);
  const double limit = r.node().controller().config().supervisor.speed_limit;
  std::printf(
      "[fall] disabled at the tilted pose: peak motor rate %.3f rad/s (limit %.3f), unpowered bits "
      "0x%x\n",
      peak, limit, r.node().output().unpowered_motion);
  ASSERT_GT(peak, limit) << "the fall must exceed the speed limit for this test to mean anything";
  EXPECT_EQ(r.node().controller().supervisor().count(), 0u)
      << "no fault for a fall while unpowered";
  EXPECT_EQ(r.node().controller().mode(), Mode::kReady);
  EXPECT_NE(r.node().output().unpowered_motion, 0);
  const auto& st = r.node().status();
  EXPECT_EQ(st.unpowered_motion, r.node().output().unpowered_motion);
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(st.drive_state[static_cast<std::size_t>(i)],
              static_cast<std::uint8_t>(control::DriveStatus::kDisabled));
  // Enabled again: the drives hold the joint where it lies; the report is cleared.
  r.host().command(CommandType::kEnable);
  r.run_until([&] { return r.node().controller().mode() != Mode::kReady; }, 2000,
              "the enable after the fall");
  r.run(5);
  EXPECT_EQ(r.node().output().unpowered_motion, 0);
}

}  // namespace
}  // namespace hip::sim::runner
