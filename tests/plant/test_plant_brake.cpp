// tests/plant/test_plant_brake.cpp: the holding brakes' stiction (sim/plant/plant.hpp): engaged on
// a mechanism that is moving, they stop it and lock it; a motor torque below the holding torque
// on a braked shaft does not creep it (a regularised slip torque would: it needs speed to produce
// torque); above the holding torque the shaft slips against the holding torque, and the lock
// lets go.
#include <gtest/gtest.h>

#include <cmath>

#include "firmware/model/default_parameters.hpp"
#include "firmware/model/inverse_dynamics.hpp"
#include "sim/plant/dc_motor.hpp"
#include "sim/plant/plant.hpp"

namespace hip::sim {
namespace {

constexpr double kDt = 1e-4;

struct BrakedPlant {
  explicit BrakedPlant(double holding_torque = 0.4)
      : p(with_brake(holding_torque)),
        plant(p, PlantOptions{}),
        kt(dc_motor_parameters(p).torque_constant) {}
  static model::Parameters<double> with_brake(double holding_torque) {
    auto q = model::default_parameters<double>();
    q.brake.fitted = true;
    q.brake.holding_torque = holding_torque;
    return q;
  }
  model::Parameters<double> p;
  Plant plant;
  double kt;

  // Runs for `seconds` with motor torque `tau` (N m, motor side) from each powered winding.
  void run(double seconds, const Eigen::Vector3d& tau) {
    std::array<MotorCommand, 3> c{};
    for (int i = 0; i < 3; ++i) {
      c[static_cast<std::size_t>(i)].power_stage_enabled = true;
      c[static_cast<std::size_t>(i)].current_demand_A = tau(i) / kt;
    }
    const int n = static_cast<int>(std::lround(seconds / kDt));
    for (int k = 0; k < n; ++k) plant.step(kDt, c);
  }
  // The motor torques that hold the pose against gravity (the model's; the plant's differ by its
  // exactness, far less than the margins below).
  Eigen::Vector3d gravity() const {
    return model::inverse_dynamics<double>(p, plant.q(), Eigen::Vector3d::Zero(),
                                           Eigen::Vector3d::Zero())
        .tau_motor;
  }
};

TEST(PlantBrake, StopsAMovingMechanismAndLocksIt) {
  BrakedPlant b;
  b.plant.reset(Eigen::Vector3d(0.1, -0.1, 0.05), Eigen::Vector3d(0.3, -0.2, 0.1));
  ASSERT_GT(b.plant.theta_dot().norm(), 0.1);
  ASSERT_LT(b.gravity().cwiseAbs().maxCoeff(), 0.3) << "the brakes must be able to hold the pose";
  b.run(0.019, Eigen::Vector3d::Zero());  // before the engage time: coasting
  EXPECT_FALSE(b.plant.locked());
  b.run(0.1, Eigen::Vector3d::Zero());
  EXPECT_TRUE(b.plant.locked());
  const Eigen::Vector3d held = b.plant.theta();
  b.run(1.0, Eigen::Vector3d::Zero());
  EXPECT_TRUE(b.plant.locked());
  EXPECT_EQ((b.plant.theta() - held).cwiseAbs().maxCoeff(), 0.0);
}

TEST(PlantBrake, ATorqueBelowTheHoldingTorqueDoesNotCreep) {
  BrakedPlant b;
  b.plant.reset(Eigen::Vector3d(0.1, -0.1, 0.05));
  b.run(0.05, Eigen::Vector3d::Zero());
  ASSERT_TRUE(b.plant.locked());
  const Eigen::Vector3d held = b.plant.theta();
  // The gravity torques and 0.3 N m more on motor 1, against the 0.4 N m brake: a
  // tanh(omega / 0.5 rad/s) slip torque would let it creep at 0.5 atanh(0.75) = 0.49 rad/s.
  const Eigen::Vector3d g = b.gravity();
  b.run(1.0, g + Eigen::Vector3d(0.3, 0.0, 0.0));
  EXPECT_TRUE(b.plant.locked());
  EXPECT_LT((b.plant.theta() - held).cwiseAbs().maxCoeff(), 1e-9);
  // With only motor 1's brake released the others still hold their shafts (stiction per
  // shaft, not the lock).
  b.plant.set_brake_output(0, false);
  b.run(0.2, g + Eigen::Vector3d(0.0, 0.2, -0.2));
  EXPECT_FALSE(b.plant.locked());
  EXPECT_LT(std::abs(b.plant.theta()(1) - held(1)), 1e-4);
  EXPECT_LT(std::abs(b.plant.theta()(2) - held(2)), 1e-4);
}

TEST(PlantBrake, ATorqueAboveTheHoldingTorqueSlips) {
  // A 0.2 N m brake (the motor's 10 A current limit gives 0.30 N m: more than the brake).
  BrakedPlant b(0.2);
  b.plant.reset(Eigen::Vector3d(0.1, -0.1, 0.05));
  b.run(0.05, b.gravity());
  ASSERT_TRUE(b.plant.locked());
  const Eigen::Vector3d held = b.plant.theta();
  b.run(0.2, b.gravity() + Eigen::Vector3d(0.28, 0.0, 0.0));
  EXPECT_FALSE(b.plant.locked());
  EXPECT_GT(b.plant.theta()(0) - held(0), 1e-3);
  EXPECT_GT(b.plant.theta_dot()(0), 0.0);
}

}  // namespace
}  // namespace hip::sim
