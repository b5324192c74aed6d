// tests/plant/test_plant_motor.cpp: the DC motor model against the analytic DC-motor solution
// and the RE 40 datasheet, and the encoder's counting.
//   L di/dt = V - R i - k omega,  J domega/dt = k i - friction
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <unsupported/Eigen/MatrixFunctions>

#include "firmware/model/default_parameters.hpp"
#include "sim/plant/dc_motor.hpp"
#include "sim/plant/encoder.hpp"
#include "sim/plant/friction.hpp"

namespace hip::sim {
namespace {

const model::Parameters<double> kParams = model::default_parameters<double>();

MotorCommand demand(double amps) { return MotorCommand{amps, true}; }

// Current step into a locked rotor, within the supply: the closed current loop's first-order lag.
TEST(PlantMotor, CurrentStepFollowsClosedLoopLag) {
  DcMotor m(dc_motor_parameters(kParams));
  const double tau = m.parameters().current_loop_time_constant;
  const double dt = 1e-4;
  double charge = 0.0;
  for (int k = 1; k <= 20; ++k) {
    charge += m.advance(demand(5.0), 0.0, dt) * dt;
    const double t = k * dt;
    EXPECT_NEAR(m.current(), 5.0 * (1.0 - std::exp(-t / tau)), 1e-12);
    EXPECT_NEAR(charge, 5.0 * (t - tau * (1.0 - std::exp(-t / tau))), 1e-15);
    EXPECT_FALSE(m.saturated());
  }
}

// A demand beyond what 24 V can drive into the winding: i(t) = V/R (1 - e^{-t R/L}) exactly.
TEST(PlantMotor, VoltageSaturatedLockedRotorFollowsLOverR) {
  DcMotorParameters mp = dc_motor_parameters(kParams);
  mp.current_limit = 1000.0;
  DcMotor m(mp);
  const double r = mp.resistance, l = mp.inductance, v = mp.supply_voltage;
  for (int k = 1; k <= 20; ++k) {
    m.advance(demand(1000.0), 0.0, 1e-4);
    EXPECT_NEAR(m.current(), v / r * (1.0 - std::exp(-k * 1e-4 * r / l)), 1e-9);
    EXPECT_TRUE(m.saturated());
    EXPECT_DOUBLE_EQ(m.voltage(), v);
  }
}

// Back-EMF: at a held speed the most current 24 V can push is (V - k omega) / R, and the
// drive's output current limit caps the demand.
TEST(PlantMotor, BackEmfLimitsAchievableCurrent) {
  const DcMotorParameters mp = dc_motor_parameters(kParams);
  for (const double omega : {0.0, 200.0, 500.0, 780.0, -300.0}) {
    DcMotor m(mp);
    for (int k = 0; k < 200; ++k) m.advance(demand(mp.current_limit), omega, 1e-4);
    const double expected = std::min(
        mp.current_limit, (mp.supply_voltage - mp.torque_constant * omega) / mp.resistance);
    EXPECT_NEAR(m.current(), expected, 1e-9 * mp.current_limit) << "omega " << omega;
  }
  DcMotor m(mp);
  m.advance(demand(-40.0), 0.0, 0.1);
  EXPECT_NEAR(m.current(), -mp.current_limit, 1e-9);
  m.advance(MotorCommand{5.0, false}, 100.0, 1e-4);
  EXPECT_EQ(m.current(), 0.0);  // bridges open
}

// Free rotor on a 24 V step: the coupled second-order DC-motor solution, x(t) = e^{At} x0 + ...,
// against the model with the shaft speed held per 0.1 ms step (the plant's coupling).
TEST(PlantMotor, VoltageStepSpeedResponseMatchesAnalytic) {
  DcMotorParameters mp = dc_motor_parameters(kParams);
  mp.current_limit = 1000.0;  // keep the bridge at full voltage throughout
  DcMotor m(mp);
  const double j = kParams.drive[0].rotor_inertia;
  const double r = mp.resistance, l = mp.inductance, k = mp.torque_constant, v = mp.supply_voltage;
  Eigen::Matrix2d a;
  a << -r / l, -k / l, k / j, 0.0;
  const Eigen::Vector2d x_ss(0.0, v / k);
  const double dt = 1e-4;
  double omega = 0.0, worst = 0.0;
  for (int n = 1; n <= 500; ++n) {
    const double i_mean = m.advance(demand(1000.0), omega, dt);
    omega += k * i_mean * dt / j;
    const Eigen::Vector2d x = x_ss + (a * (n * dt)).exp() * (Eigen::Vector2d::Zero() - x_ss);
    worst = std::max(worst, std::abs(omega - x(1)) / (v / k));
  }
  std::printf("free-rotor 24 V step: max speed error %.3e of no-load speed\n", worst);
  EXPECT_LT(worst, 0.01);
  EXPECT_NEAR(omega, v / k, 1e-3 * v / k);
}

// Datasheet: with its own friction (no-load current 137 mA) the RE 40 24 V runs at 7580 rpm.
TEST(PlantMotor, NoLoadSpeedAt24VMatchesDatasheet) {
  DcMotor m(dc_motor_parameters(kParams));
  const model::Drive<double>& d = kParams.drive[0];
  const ShaftFriction f{d.viscous, d.coulomb, 0.1};  // direct drive: link and motor speeds agree
  double omega = 0.0;
  for (int n = 0; n < 5000; ++n) {  // 0.5 s, > 100 mechanical time constants
    const double i_mean = m.advance(demand(kParams.current_limit), omega, 1e-4);
    omega += (kParams.motor.torque_constant * i_mean - friction_torque(f, omega)) * 1e-4 /
             d.rotor_inertia;
  }
  const double rpm = omega * 60.0 / (2.0 * std::numbers::pi);
  std::printf(
      "no-load speed at 24 V: %.1f rpm (datasheet 7580), current %.3f A (datasheet 0.137)\n", rpm,
      m.current());
  EXPECT_NEAR(rpm, 7580.0, 0.005 * 7580.0);
  EXPECT_NEAR(m.current(), 0.137, 0.005);
  EXPECT_TRUE(m.saturated());
}

TEST(PlantEncoder, CountsQuantiseWrapAndLatch) {
  EncoderConfig c;
  const double count = 2.0 * std::numbers::pi / 4096.0;
  EXPECT_EQ(QuadratureEncoder::counts_for(c, 0.0), 0);
  EXPECT_EQ(QuadratureEncoder::counts_for(c, 0.5 * count), 0);
  EXPECT_EQ(QuadratureEncoder::counts_for(c, 1.5 * count), 1);
  EXPECT_EQ(QuadratureEncoder::counts_for(c, -0.5 * count), -1);
  EXPECT_EQ(QuadratureEncoder::counts_for(c, 2.0 * std::numbers::pi + 0.5 * count), 4096);
  c.index_offset = 2147483647;  // the counter wraps like the drive's 32-bit register
  EXPECT_EQ(QuadratureEncoder::counts_for(c, 1.5 * count), -2147483647 - 1);
  c.index_offset = 1000;
  c.counts_per_turn = 2000;
  QuadratureEncoder e(c);
  EXPECT_EQ(e.counts(), 1000);
  e.update(std::numbers::pi + 1e-9);
  EXPECT_EQ(e.counts(), 2000);
  EXPECT_EQ(e.latched(), 1000);
  e.latch();
  e.update(0.0);
  EXPECT_EQ(e.latched(), 2000);
  EXPECT_EQ(e.counts(), 1000);
  e.set_lost(true);
  e.update(std::numbers::pi);
  EXPECT_FALSE(e.ok());
  EXPECT_EQ(e.counts(), 1000);  // frozen
  EXPECT_THROW(QuadratureEncoder(EncoderConfig{0, 0}), std::invalid_argument);
}

}  // namespace
}  // namespace hip::sim
