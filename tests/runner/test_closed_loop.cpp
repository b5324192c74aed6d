// tests/runner/test_closed_loop.cpp: the closed loop in lockstep (firmware node, bus with bit
// timing and arbitration, three emulated EPOS4 drives, Simbody plant) on the paper trajectory
// (eq. 36, 8 s after the approach). Error = the angle between R(q_desired) and the plant's true
// R(q), over the eq. 36 part. Each figure is asserted within 1.5x of its stored baseline
// (tests/baselines/, tests/common/baseline.hpp), so a regression shows; the README quotes them.
// Cases: default parameters (computed torque + PID, and PID alone with the same gains), the
// firmware stalled for 5 periods once a second, plant masses +20 % off the model, and the leg
// payload (config/leg_payload.toml, 12:1 gearhead).
// Built twice: test_runner (the node in double, as on Linux) and test_closed_loop_float (the node
// as the MCU builds it, control data in float: firmware/app/real.hpp), with baselines of their own.
#include <gtest/gtest.h>

#include <cstdio>

#include "firmware/model/default_parameters.hpp"
#include "sim/runner/paper_run.hpp"
#include "tests/common/baseline.hpp"

namespace hip::sim::runner {
namespace {

#ifdef HIP_APP_REAL_FLOAT
constexpr const char* kVariant = "_float";
#else
constexpr const char* kVariant = "";
#endif

void expect_baseline(const std::string& key, const std::string& what, double measured) {
  test::expect_near_baseline("closed_loop_" + key + kVariant,
                             what + (kVariant[0] ? " (node in float)" : ""), measured);
}

PaperRunResult paper(const model::Parameters<double>& model, const model::Parameters<double>& plant,
                     bool feedforward) {
  LockstepRunner r(paper_options(model, plant, feedforward));
  const PaperRunResult res = run_paper(r);
  std::printf(
      "[paper %s] rms %.4f deg, max %.4f deg, peak motor torque %.4f %.4f %.4f N m, measured worst "
      "cycle %.1f %%, "
      "TPDOs missed %llu, faults %llu %s, real-time factor %.2f\n",
      feedforward ? "CT+PID" : "PID", res.rms_error_deg, res.max_error_deg, res.peak_torque_Nm[0],
      res.peak_torque_Nm[1], res.peak_torque_Nm[2], res.measured_worst_cycle_pct,
      static_cast<unsigned long long>(res.tpdo_missed), static_cast<unsigned long long>(res.faults),
      res.first_fault.c_str(), res.real_time_factor);
  return res;
}

TEST(RunnerClosedLoop, PaperTrajectoryDefaultParameters) {
  const auto p = model::default_parameters<double>();
  const PaperRunResult ct = paper(p, p, true);
  const PaperRunResult pid = paper(p, p, false);
  EXPECT_GT(ct.main_samples, 7900u);
  EXPECT_EQ(ct.faults, 0u);
  EXPECT_EQ(ct.tpdo_missed, 0u);
  // Bus load by hand (bus_load.hpp): SYNC 55 + 3 x (RPDO1 75 + TPDO1 95) = 565 bits worst case,
  // plus one 8-byte host frame 135 = 700, at 1 us per bit in the 1000 us period. Measured: the
  // fullest SYNC period while moving holds exactly the cyclic frames and one host frame (the host
  // frame steps aside for heartbeats and event-timer TPDOs), 700 bits: the stored baseline.
  EXPECT_DOUBLE_EQ(ct.cyclic_worst_case_pct, 56.5);
  EXPECT_DOUBLE_EQ(ct.with_host_traffic_pct, 70.0);
  EXPECT_NEAR(ct.measured_worst_cycle_pct, 70.0, 1e-9);
  expect_baseline("paper_rms_deg", "paper trajectory, default parameters: RMS error, deg",
                  ct.rms_error_deg);
  expect_baseline("paper_max_deg", "paper trajectory, default parameters: max error, deg",
                  ct.max_error_deg);
  expect_baseline("paper_pid_alone_ratio",
                  "paper trajectory: RMS error of PID alone / computed torque + PID",
                  pid.rms_error_deg / ct.rms_error_deg);
}

// The firmware's thread stalled for 5 periods once a second during eq. 36 (as a loaded host
// stalls the Linux port: runner.two_process_paper sees 2-6 ms now and then): the drives hold the
// last torque, and the next step must integrate the time that really passed (controller.hpp), or
// the observer's innovation of 5 periods' motion reads as a rate 5x too high and the PID kicks.
TEST(RunnerClosedLoop, PaperTrajectoryThroughFirmwareStalls) {
  const auto p = model::default_parameters<double>();
  LockstepRunner r(paper_options(p, p, true));
  int stalls = 0;
  r.on_cycle = [&](LockstepRunner& rr) {
    if (rr.cycle_index() % 1000 == 500 && rr.node().controller().mode() == control::Mode::kMoving &&
        rr.node().output().telemetry.phase == control::MotionPhase::kMain) {
      rr.stall_firmware(5);
      ++stalls;
    }
  };
  const PaperRunResult res = run_paper(r);
  std::printf("[paper, %d stalls of 5 periods] rms %.4f deg, max %.4f deg, faults %llu %s\n",
              stalls, res.rms_error_deg, res.max_error_deg,
              static_cast<unsigned long long>(res.faults), res.first_fault.c_str());
  EXPECT_GE(stalls, 7);
  EXPECT_EQ(res.faults, 0u);
  expect_baseline("stalls_rms_deg",
                  "paper trajectory, 5-period firmware stalls once a second: RMS error, deg",
                  res.rms_error_deg);
  expect_baseline("stalls_max_deg",
                  "paper trajectory, 5-period firmware stalls once a second: max error, deg",
                  res.max_error_deg);
}

TEST(RunnerClosedLoop, PaperTrajectoryPlantMassesTwentyPercentOff) {
  const auto p = model::default_parameters<double>();
  const PaperRunResult ct = paper(p, scale_masses(p, 1.2), true);
  EXPECT_EQ(ct.faults, 0u);
  expect_baseline("masses_plus20_rms_deg", "paper trajectory, plant masses +20 %: RMS error, deg",
                  ct.rms_error_deg);
}

TEST(RunnerClosedLoop, PaperTrajectoryLegPayload) {
  const auto p = model::leg_payload_parameters<double>();
  const PaperRunResult ct = paper(p, p, true);
  std::printf("[leg payload] gearhead %.0f:1 on every axis\n", p.drive[0].gear_ratio);
  for (const auto& d : p.drive) EXPECT_DOUBLE_EQ(d.gear_ratio, 12.0);  // what the sizing picks
  for (double t : ct.peak_torque_Nm) EXPECT_LT(t, p.current_limit * p.motor.torque_constant);
  EXPECT_EQ(ct.faults, 0u);
  expect_baseline("leg_rms_deg", "paper trajectory, leg payload: RMS error, deg", ct.rms_error_deg);
  expect_baseline("leg_max_deg", "paper trajectory, leg payload: max error, deg", ct.max_error_deg);
}

}  // namespace
}  // namespace hip::sim::runner
