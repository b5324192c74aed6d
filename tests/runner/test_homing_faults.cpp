// tests/runner/test_homing_faults.cpp: the homing faults end to end in lockstep (firmware node,
// bus, three emulated EPOS4 in homing mode, the plant with its stops and holding brakes): a stop
// that is not there, a homing that runs out of time and a current threshold below the load each
// end in their own fault on the chain being homed, with every drive disabled and its brake
// engaged, and the pose drifting from where the fault latched by no more than its stored
// baseline over the second after it, the brakes' stiction locking it at rest within 50 ms and
// holding it from then on. And the pacing of the homing's SDO transfers
// (homing_sequence.cpp: take_sdo_slot): with the runner's power-up seeds 2-4 the configuration
// once held a TPDO past the collection deadline period after period until feedback_missing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>

#include "firmware/model/default_parameters.hpp"
#include "sim/runner/homing_run.hpp"
#include "sim/runner/paper_run.hpp"
#include "sim/runner/telemetry_log.hpp"
#include "tests/common/baseline.hpp"

namespace hip::sim::runner {
namespace {

constexpr double kRadToDeg = 57.295779513082320876798154814105;

LockstepOptions uncalibrated(std::uint64_t start_seed, const model::HomingParameters<double>& h) {
  auto p = model::default_parameters<double>();
  p.brake.fitted = true;
  LockstepOptions o = paper_options(p, p, true);
  o.record_bus = false;
  use_unknown_start(o, start_seed, h);
  return o;
}

struct FaultRun {
  control::FaultCode fault = control::FaultCode::kNone;
  std::uint8_t axis = control::kAllAxes;
  double fault_s = 0;    // when the controller entered fault
  double drift_deg = 0;  // the largest pose change from there over the next second
  // The largest pose change from the first cycle the brakes lock the mechanism at rest (the plant's
  // lock: all three holding, every motor below its lock speed) to the end of that second: the
  // stiction brakes hold the joint, so what drifts at all drifts before they have stopped it.
  double held_drift_deg = 0;
  double held_s = 0;  // when the lock engaged, from the fault
};

// Homes `o` expecting a fault, then watches the drives and the pose for one second.
FaultRun run_to_fault(const LockstepOptions& o) {
  LockstepRunner r(o);
  FaultRun f;
  bool armed = false, held = false;
  Eigen::Vector3d q_fault = Eigen::Vector3d::Zero(), q_held = Eigen::Vector3d::Zero();
  r.on_cycle = [&](LockstepRunner& rr) {
    if (!armed && rr.node().controller().mode() == control::Mode::kFault) {
      armed = true;
      q_fault = rr.plant().q();
      f.fault_s = static_cast<double>(rr.now()) * 1e-9;
    }
    if (armed)
      f.drift_deg = std::max(f.drift_deg, orientation_error(q_fault, rr.plant().q()) * kRadToDeg);
    if (armed && !held && rr.plant().locked()) {
      held = true;
      q_held = rr.plant().q();
      f.held_s = static_cast<double>(rr.now()) * 1e-9 - f.fault_s;
    }
    if (held)
      f.held_drift_deg =
          std::max(f.held_drift_deg, orientation_error(q_held, rr.plant().q()) * kRadToDeg);
  };
  EXPECT_THROW(r.home(), LockstepStall);
  r.run(1000);
  const auto& sup = r.node().controller().supervisor();
  EXPECT_EQ(r.node().controller().mode(), control::Mode::kFault);
  if (sup.count() > 0) {
    f.fault = sup.fault(0).code;
    f.axis = sup.fault(0).axis;
  }
  for (int i = 0; i < 3; ++i) {
    EXPECT_NE(r.drive(i).state(), canopen::cia402::State::kOperationEnabled) << "drive " << i + 1;
    EXPECT_TRUE(r.plant().brake_holding(i)) << "drive " << i + 1;
  }
  EXPECT_NE(r.node().homing().phase(), app::HomingSequence::Phase::kHome);
  // The lock engages within the brakes' 20 ms engage time plus the slip that stops the chain,
  // and holds for the rest of the second.
  EXPECT_TRUE(held) << "the brakes never locked the mechanism";
  EXPECT_LE(f.held_s, 0.05);
  EXPECT_EQ(f.held_drift_deg, 0.0);
  std::printf("fault at %.3f s: drift %.4f deg; locked %.3f s later, drift after %.6f deg\n",
              f.fault_s, f.drift_deg, f.held_s, f.held_drift_deg);
  return f;
}

TEST(HomingFaults, StopNotThere) {
  // The plant has no stops: chain 1 runs on past the whole stop box without the current rising.
  LockstepOptions o = uncalibrated(3, {});
  o.plant.stops.enabled = false;
  const FaultRun f = run_to_fault(o);
  EXPECT_EQ(control::fault_name(f.fault), "homing_stop_not_found");
  EXPECT_EQ(f.axis, 0);
  test::expect_near_baseline(
      "homing_stop_not_found_drift_deg",
      "homing without stops (start seed 3, brake): pose drift in the second after the fault, deg",
      f.drift_deg);
}

TEST(HomingFaults, Timeout) {
  // One second per axis: chain 1 (start 0.073 rad) is still on its way to the stop at 0.7 rad.
  model::HomingParameters<double> h;
  h.axis_timeout = 1.0;
  const FaultRun f = run_to_fault(uncalibrated(1, h));
  EXPECT_EQ(control::fault_name(f.fault), "homing_timeout");
  EXPECT_EQ(f.axis, 0);
  EXPECT_NEAR(f.fault_s, 1.27, 0.05);  // configuration, enable, then the axis's second
  test::expect_near_baseline(
      "homing_timeout_drift_deg",
      "homing timeout (1 s, start seed 1, brake): pose drift in the second after the fault, deg",
      f.drift_deg);
}

TEST(HomingFaults, ThresholdBelowTheLoad) {
  // 2 A, below the gravity and friction load of chain 1 at its start: the threshold trips at once.
  model::HomingParameters<double> h;
  h.current_threshold = 2.0;
  // Start seed 1: chain 1 at 0.073 rad, below its index at 0.35 rad, so the search back from the
  // trip runs towards the lower stop and meets no index within the stop-to-index distance.
  const FaultRun f = run_to_fault(uncalibrated(1, h));
  EXPECT_EQ(control::fault_name(f.fault), "homing_threshold_early");
  EXPECT_EQ(f.axis, 0);
  test::expect_near_baseline(
      "homing_threshold_early_seed1_drift_deg",
      "homing threshold 2 A (start seed 1, brake): pose drift in the second after the fault, deg",
      f.drift_deg);
}

// The runner's power-up seed moves the drives' heartbeats and start-up against the SDO traffic.
// Through configuration, enabling and the first second of chain 1's search: no fault, and no axis
// without fresh feedback two cycles in a row.
TEST(HomingFaults, RunnerSeedsKeepTheFeedbackThroughConfiguration) {
  for (std::uint64_t seed : {2u, 3u, 4u}) {
    LockstepOptions o = uncalibrated(1, {});
    o.seed = seed;
    LockstepRunner r(o);
    int run = 0, longest = 0;
    r.on_cycle = [&](LockstepRunner& rr) {
      const auto& m = rr.node().master();
      bool stale = false;
      for (std::size_t i = 0; i < 3; ++i)
        stale = stale || (m.operational() && !m.feedback(i).fresh);
      run = stale ? run + 1 : 0;
      longest = std::max(longest, run);
    };
    r.run_until([&] { return r.node().controller().mode() == control::Mode::kHomingRequired; },
                5000, "homing required");
    r.host().command(control::CommandType::kHome);
    r.run_until([&] { return r.node().homing().phase() == app::HomingSequence::Phase::kHome; },
                1000, "the homing configured and enabled");
    r.run(1000);
    EXPECT_EQ(r.node().controller().mode(), control::Mode::kHoming) << "runner seed " << seed;
    EXPECT_EQ(r.node().controller().supervisor().count(), 0u) << "runner seed " << seed;
    EXPECT_LE(longest, 1) << "runner seed " << seed;
  }
}

}  // namespace
}  // namespace hip::sim::runner
