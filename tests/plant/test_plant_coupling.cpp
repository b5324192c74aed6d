// tests/plant/test_plant_coupling.cpp: the plant as the drives see it: signs and units from a
// current demand to motion and encoder counts on each axis, the encoder offsets and faults,
// determinism (bit-identical outputs), the multirate coupling against the every-step mode, and
// one-line errors for poses the mechanism cannot take.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "firmware/model/default_parameters.hpp"
#include "sim/plant/plant.hpp"

namespace hip::sim {
namespace {

using Vec3 = Eigen::Vector3d;

std::array<MotorCommand, 3> currents(double a0, double a1, double a2) {
  return {MotorCommand{a0, true}, MotorCommand{a1, true}, MotorCommand{a2, true}};
}

// Positive current on one axis: positive motor torque, speed, angle and counts on that axis.
TEST(PlantCoupling, PositiveCurrentTurnsEachAxisPositive) {
  const model::Parameters<double> p = model::default_parameters<double>();
  PlantOptions o;
  o.gravity = false;
  for (int axis = 0; axis < 3; ++axis) {
    Plant plant(p, o);
    std::array<MotorCommand, 3> c = currents(0.0, 0.0, 0.0);
    c[static_cast<std::size_t>(axis)].current_demand_A = 5.0;
    for (int k = 0; k < 500; ++k) plant.step(1e-4, c);  // 50 ms
    const MotorFeedback f = plant.feedback(axis);
    EXPECT_NEAR(f.current_A, 5.0, 1e-6);
    EXPECT_GT(f.velocity_rad_s, 0.1);
    EXPECT_GT(plant.motor_angles()(axis), 1e-3);
    EXPECT_GT(f.encoder_counts, 0);
    EXPECT_EQ(f.encoder_counts,
              QuadratureEncoder::counts_for(EncoderConfig{4096, 0}, plant.motor_angles()(axis)));
    EXPECT_TRUE(f.encoder_ok);
    EXPECT_DOUBLE_EQ(f.supply_voltage_V, 24.0);
    EXPECT_NEAR(plant.motor_torques()(axis), p.motor.torque_constant * 5.0, 1e-6);
    EXPECT_EQ(plant.encoder(axis).latched(), 0);  // latched at reset, not since
    plant.latch_encoders();
    EXPECT_EQ(plant.encoder(axis).latched(), f.encoder_counts);
  }
}

// An index offset shifts the counts; a lost encoder freezes them and reports it.
TEST(PlantCoupling, EncoderOffsetAndLoss) {
  const model::Parameters<double> p = model::default_parameters<double>();
  PlantOptions o;
  o.encoder_index_offset = {100, -7, 123456};
  Plant plant(p, o);
  plant.reset(Vec3(0.0, 0.0, 0.0));
  EXPECT_EQ(plant.feedback(0).encoder_counts, 100);
  EXPECT_EQ(plant.feedback(1).encoder_counts, -7);
  EXPECT_EQ(plant.feedback(2).encoder_counts, 123456);
  plant.encoder(1).set_lost(true);
  for (int k = 0; k < 100; ++k) plant.step(1e-4, currents(0.0, 2.0, 0.0));
  EXPECT_FALSE(plant.feedback(1).encoder_ok);
  EXPECT_EQ(plant.feedback(1).encoder_counts, -7);
}

struct Trace {
  std::vector<double> values;
  std::vector<std::int32_t> counts;
};

Trace run(double mechanics_interval) {
  const model::Parameters<double> p = model::leg_payload_parameters<double>();
  PlantOptions o;
  o.mechanics_interval = mechanics_interval;
  Plant plant(p, o);
  plant.reset(Vec3(0.1, 0.2, -0.1));
  Trace t;
  for (int k = 0; k < 3000; ++k) {
    // A varying demand with steps at every "SYNC" (1 ms), like CST mode.
    const double s = static_cast<double>(k / 10) * 1e-3;
    plant.step(1e-4, currents(2.0 * std::sin(7.0 * s), -1.5 * std::cos(5.0 * s),
                              3.0 * std::sin(3.0 * s + 1.0)));
    for (int i = 0; i < 3; ++i) {
      const MotorFeedback f = plant.feedback(i);
      t.values.push_back(f.current_A);
      t.values.push_back(f.velocity_rad_s);
      t.counts.push_back(f.encoder_counts);
    }
    t.values.push_back(plant.theta()(0));
  }
  return t;
}

TEST(PlantCoupling, SameInputsGiveBitIdenticalOutputs) {
  const Trace a = run(1e-3), b = run(1e-3);
  ASSERT_EQ(a.values.size(), b.values.size());
  EXPECT_EQ(0, std::memcmp(a.values.data(), b.values.data(), a.values.size() * sizeof(double)));
  EXPECT_EQ(a.counts, b.counts);
}

// The 1 ms multirate coupling against integrating the mechanism at every 0.1 ms exchange step.
TEST(PlantCoupling, MultirateAgreesWithEveryStepIntegration) {
  const Trace a = run(1e-3), b = run(1e-4);
  double worst_angle = 0.0;
  std::int32_t worst_counts = 0;
  for (std::size_t k = 0; k < a.counts.size(); ++k)
    worst_counts = std::max(worst_counts, std::abs(a.counts[k] - b.counts[k]));
  // Seven values per step; theta_1 is the last. Compare at the ends of the 1 ms intervals.
  for (std::size_t k = 9 * 7 + 6; k < a.values.size(); k += 10 * 7)
    worst_angle = std::max(worst_angle, std::abs(a.values[k] - b.values[k]));
  std::printf(
      "multirate (1 ms) vs every step (0.1 ms): theta_1 within %.3e rad, counts within %d over 0.3 "
      "s\n",
      worst_angle, worst_counts);
  EXPECT_LT(worst_angle, 1e-4);
  EXPECT_LE(worst_counts, 2);
}

// Intervals ended by close_interval() at irregular "SYNCs" (every 0.9-1.1 ms, as in real time,
// realtime_sim.hpp), with the demand stepping there, against integrating at every 0.1 ms step:
// the same agreement as the regular 1 ms intervals; q() right after a close is the pose then.
TEST(PlantCoupling, IntervalsClosedAtTheSyncsAgreeWithEveryStepIntegration) {
  const model::Parameters<double> p = model::leg_payload_parameters<double>();
  PlantOptions synced;
  synced.mechanics_interval = 1.5e-3;  // the fallback; the SYNCs close them first
  synced.max_step = 1.5e-3;
  PlantOptions every;
  every.mechanics_interval = 1e-4;
  Plant a(p, synced), b(p, every);
  a.reset(Vec3(0.1, 0.2, -0.1));
  b.reset(Vec3(0.1, 0.2, -0.1));
  a.close_interval();  // at the start: nothing to close
  EXPECT_EQ(a.time(), 0.0);
  const int gaps[] = {9, 11, 10, 10, 9, 11, 11, 9};
  std::array<MotorCommand, 3> c = currents(0, 0, 0);
  double worst_q = 0.0, worst_theta = 0.0;
  int k = 0, syncs = 0;
  for (int g = 0; k < 3000; ++g) {
    const double s = static_cast<double>(k) * 1e-4;
    c = currents(2.0 * std::sin(7.0 * s), -1.5 * std::cos(5.0 * s), 3.0 * std::sin(3.0 * s + 1.0));
    for (int i = 0; i < gaps[g % 8]; ++i, ++k) {
      a.step(1e-4, c);
      b.step(1e-4, c);
    }
    a.close_interval();
    ++syncs;
    EXPECT_NEAR(a.time(), b.time(), 1e-12);
    worst_q = std::max(worst_q, (a.q() - b.q()).cwiseAbs().maxCoeff());
    worst_theta = std::max(worst_theta, (a.theta() - b.theta()).cwiseAbs().maxCoeff());
  }
  std::printf(
      "intervals closed at %d irregular SYNCs vs every step: q within %.3e rad, theta within %.3e "
      "rad\n",
      syncs, worst_q, worst_theta);
  EXPECT_LT(worst_q, 1e-4);
  EXPECT_LT(worst_theta, 1e-4);
}

TEST(PlantCoupling, UnreachablePoseIsRejectedWithOneLine) {
  Plant plant(model::default_parameters<double>());
  try {
    plant.reset(Vec3(std::nan(""), 0.0, 0.0));
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::strchr(e.what(), '\n'), nullptr);
    EXPECT_NE(std::strstr(e.what(), "plant:"), nullptr);
  }
}

}  // namespace
}  // namespace hip::sim
