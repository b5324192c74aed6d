// tests/runner/test_closed_loop.cpp: the closed loop in lockstep (firmware node, bus with bit
// timing and arbitration, three emulated EPOS4 drives, Simbody plant) on the paper trajectory
// (eq. 36, 8 s after the approach). Error = the angle between R(q_desired) and the plant's true
// R(q), over the eq. 36 part. Targets of issue 6, asserted as they are: default parameters RMS <
// 0.08 deg, max < 0.25 deg, PID alone (same gains) at least 5x the RMS; plant masses +20 % off
// the model RMS < 0.15 deg; the leg payload (config/leg_payload.toml, 12:1 gearhead) stated.
// Measured (printed by every test): 0.0175 deg RMS, 0.042 deg max, PID alone 0.2745 deg (15.7x);
// +20 %: 0.030 deg; leg: 0.031 deg RMS, 0.081 deg max. What got there from 0.085 deg / 3.0x: the
// encoder reading as the centre of its count (firmware/canopen/units.hpp; the plant's encoder
// floors, like a real counter) and the PID acting on the motion observer's angle and rate
// (firmware/control/motion_observer.hpp) instead of filtered differences.
#include <cstdio>

#include <gtest/gtest.h>

#include "firmware/model/default_parameters.hpp"
#include "sim/runner/paper_run.hpp"

namespace hip::sim::runner {
namespace {

PaperRunResult paper(const model::Parameters<double>& model, const model::Parameters<double>& plant,
                     bool feedforward) {
  LockstepRunner r(paper_options(model, plant, feedforward));
  const PaperRunResult res = run_paper(r);
  std::printf("[paper %s] rms %.4f deg, max %.4f deg, peak motor torque %.4f %.4f %.4f N m, bus load %.1f %%, "
              "deadline misses %llu, faults %llu %s, real-time factor %.2f\n",
              feedforward ? "CT+PID" : "PID", res.rms_error_deg, res.max_error_deg, res.peak_torque_Nm[0],
              res.peak_torque_Nm[1], res.peak_torque_Nm[2], res.bus_load_worst_pct,
              static_cast<unsigned long long>(res.deadline_misses), static_cast<unsigned long long>(res.faults),
              res.first_fault.c_str(), res.real_time_factor);
  return res;
}

TEST(RunnerClosedLoop, PaperTrajectoryDefaultParameters) {
  const auto p = model::default_parameters<double>();
  const PaperRunResult ct = paper(p, p, true);
  const PaperRunResult pid = paper(p, p, false);
  EXPECT_GT(ct.main_samples, 7900u);
  EXPECT_EQ(ct.faults, 0u);
  EXPECT_EQ(ct.deadline_misses, 0u);
  EXPECT_LT(ct.rms_error_deg, 0.08);
  EXPECT_LT(ct.max_error_deg, 0.25);
  EXPECT_GT(pid.rms_error_deg, 5.0 * ct.rms_error_deg);
}

TEST(RunnerClosedLoop, PaperTrajectoryPlantMassesTwentyPercentOff) {
  const auto p = model::default_parameters<double>();
  const PaperRunResult ct = paper(p, scale_masses(p, 1.2), true);
  EXPECT_EQ(ct.faults, 0u);
  EXPECT_LT(ct.rms_error_deg, 0.15);
}

TEST(RunnerClosedLoop, PaperTrajectoryLegPayload) {
  const auto p = model::leg_payload_parameters<double>();
  const PaperRunResult ct = paper(p, p, true);
  std::printf("[leg payload] gearhead %.0f:1 on every axis\n", p.drive[0].gear_ratio);
  for (const auto& d : p.drive) EXPECT_DOUBLE_EQ(d.gear_ratio, 12.0);  // what the sizing picks
  for (double t : ct.peak_torque_Nm) EXPECT_LT(t, p.current_limit * p.motor.torque_constant);
  EXPECT_EQ(ct.faults, 0u);
  EXPECT_LT(ct.rms_error_deg, 0.15);
  EXPECT_LT(ct.max_error_deg, 0.5);
}

}  // namespace
}  // namespace hip::sim::runner
