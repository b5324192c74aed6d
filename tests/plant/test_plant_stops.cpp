// tests/plant/test_plant_stops.cpp: the proximal links' mechanical stops (sim/plant/pin_stop.hpp)
// and the encoder's index channel: a motor torque pressing a link into its stop leaves it at the
// stop plus the contact's give (torque / stiffness, within the mechanism's other loads); the
// stops change nothing away from them; the index pulse is counted once per crossing, in either
// direction, and latches the count of its own angle.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "firmware/model/default_parameters.hpp"
#include "firmware/model/homing_parameters.hpp"
#include "firmware/model/inverse_dynamics.hpp"
#include "sim/plant/plant.hpp"

namespace hip::sim {
namespace {

PlantOptions with_stops() {
  PlantOptions o;
  const model::StopParameters<double> s{};
  o.stops = PinStops{true, s.lower, s.upper, s.stiffness, s.damping};
  o.encoder_index_angle = {0.35, 0.45, 0.55};
  return o;
}

TEST(PlantStops, ALinkPressedIntoItsStopRestsThere) {
  const auto p = model::default_parameters<double>();
  Plant plant(p, with_stops());
  plant.reset(Eigen::Vector3d::Zero());
  // Motor 1 runs up at 0.3 rad/s into its stop and then pushes with 0.36 N m (12 A), as homing
  // does; the other two hold their angles (PD, like their drives holding position).
  const Eigen::Vector3d theta0 = plant.theta();
  constexpr double kPush = 0.36;
  for (int k = 0; k < 40000; ++k) {  // 4 s at 0.1 ms
    const Eigen::Vector3d th = plant.theta(), w = plant.theta_dot();
    Eigen::Vector3d tau;
    tau(0) = std::clamp(5.0 * (0.3 - w(0)), -kPush, kPush);
    for (int i = 1; i < 3; ++i)
      tau(i) = std::clamp(-20.0 * (th(i) - theta0(i)) - 0.5 * w(i), -0.45, 0.45);
    plant.step_torque(1e-4, tau);
  }
  const double upper = model::StopParameters<double>{}.upper[0];
  const double give = kPush / model::StopParameters<double>{}.stiffness;
  EXPECT_GT(plant.theta()(0), upper);
  // At rest the stop carries the push less what holds the pose against gravity (the model's
  // static motor torque there): the give is that over the stiffness.
  const auto hold = model::inverse_dynamics<double>(p, plant.q(), Eigen::Vector3d::Zero(),
                                                    Eigen::Vector3d::Zero());
  const double k = model::StopParameters<double>{}.stiffness;
  EXPECT_NEAR(plant.theta()(0) - upper, (kPush - hold.tau_motor(0)) / k, 0.02 * give);
  EXPECT_NEAR(plant.theta_dot()(0), 0.0, 1e-3);
  // It passed the index at 0.35 rad once on its way up, and latched that angle's count.
  EXPECT_EQ(plant.encoder(0).index_pulses(), 1u);
  EXPECT_EQ(plant.encoder(0).index_counts(),
            QuadratureEncoder::counts_for(plant.encoder(0).config(), 0.35));
}

TEST(PlantStops, AwayFromTheStopsNothingChanges) {
  const auto p = model::default_parameters<double>();
  Plant a(p), b(p, with_stops());
  a.reset(Eigen::Vector3d(0.1, -0.2, 0.1));
  b.reset(Eigen::Vector3d(0.1, -0.2, 0.1));
  for (int k = 0; k < 3000; ++k) {
    const Eigen::Vector3d tau(0.01 * std::sin(k * 1e-3), -0.01, 0.005);
    a.step_torque(1e-4, tau);
    b.step_torque(1e-4, tau);
  }
  EXPECT_EQ(a.theta(), b.theta());  // bit-identical
  EXPECT_EQ(a.encoder(1).counts(), b.encoder(1).counts());
}

TEST(EncoderIndex, OnePulsePerCrossingLatchedAtItsAngle) {
  EncoderConfig c;
  c.index_angle = 0.5;
  QuadratureEncoder e(c);
  e.reset_index(0.0);
  e.update(0.49);
  EXPECT_EQ(e.index_pulses(), 0u);
  e.update(0.6);  // up through 0.5
  EXPECT_EQ(e.index_pulses(), 1u);
  EXPECT_EQ(e.index_counts(), QuadratureEncoder::counts_for(c, 0.5));
  e.update(0.4);  // back down through it
  EXPECT_EQ(e.index_pulses(), 2u);
  e.update(0.5 + 2 * 6.283185307179586 + 0.1);  // two turns in one step: the two pulses above
  EXPECT_EQ(e.index_pulses(), 5u);
  EXPECT_EQ(e.index_counts(), QuadratureEncoder::counts_for(c, 0.5 + 2 * 6.283185307179586));
}

}  // namespace
}  // namespace hip::sim
