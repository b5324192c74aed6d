// tests/model/test_sizing.cpp: the paper's trajectory (eq. 36) against the motor: the peak link
// torque compared with the paper's 30.15 N mm, and the gearhead choice of
// leg_payload_parameters() recomputed from the catalogue.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "firmware/model/default_parameters.hpp"
#include "firmware/model/dynamics.hpp"
#include "model_test_fixtures.hpp"

namespace hip::model {
namespace {

struct Peaks {
  double link = 0.0;         // N m, max |tau_link| over chains and time
  double motor = 0.0;        // N m, max |motor shaft torque|
  double motor_speed = 0.0;  // rad/s
  double motor_rms = 0.0;    // N m, worst chain's RMS motor torque over the 8 s
};

bool identical_drive(const Parameters<double>& a, const Parameters<double>& b) {
  for (std::size_t i = 0; i < 3; ++i) {
    if (a.drive[i].gear_ratio != b.drive[i].gear_ratio ||
        a.drive[i].gear_efficiency != b.drive[i].gear_efficiency ||
        a.drive[i].rotor_inertia != b.drive[i].rotor_inertia) {
      return false;
    }
  }
  return true;
}

// t in [0, 8] s at 1 ms, as the paper's Figure 4.
Peaks peaks_along_paper_trajectory(const Parameters<double>& p) {
  Peaks pk;
  Vec3<double> sum_sq = Vec3<double>::Zero();
  for (int k = 0; k <= 8000; ++k) {
    const test::TrajectorySample s = test::paper_trajectory(k * 1e-3);
    const IkResult<double> ik = inverse_kinematics(s.q);
    EXPECT_EQ(ik.status, KinStatus::kOk);
    const Vec3<double> td = theta_rate(ik.theta, s.q, s.qdot);
    const Vec3<double> tdd = theta_accel(ik.theta, s.q, s.qdot, s.qddot);
    pk.link = std::max(pk.link, link_torques(p, ik.theta, s.q, td, tdd).cwiseAbs().maxCoeff());
    const Vec3<double> tm = motor_torques(p, ik.theta, s.q, td, tdd);
    pk.motor = std::max(pk.motor, tm.cwiseAbs().maxCoeff());
    sum_sq += tm.cwiseProduct(tm);
    pk.motor_speed = std::max(pk.motor_speed, p.drive[0].gear_ratio * td.cwiseAbs().maxCoeff());
  }
  pk.motor_rms = std::sqrt(sum_sq.maxCoeff() / 8001.0);
  return pk;
}

TEST(Sizing, PaperTrajectoryPeakTorqueAgainstThePaper) {
  const Parameters<double> p = default_parameters<double>();
  Parameters<double> no_gravity = p;
  no_gravity.gravity.setZero();
  const Peaks with_g = peaks_along_paper_trajectory(p);
  const Peaks inertial = peaks_along_paper_trajectory(no_gravity);
  std::printf(
      "eq. 36 peak link torque: %.2f N mm with gravity, %.2f N mm inertial only "
      "(paper: 30.15 N mm)\n",
      with_g.link * 1e3, inertial.link * 1e3);
  // The paper's figure is of the inertial order: our gravity-free peak, as the README states...
  EXPECT_NEAR(inertial.link * 1e3, 24.6, 0.05);
  // ...while the links' own weight, off-centre about O, dominates once gravity acts.
  EXPECT_NEAR(with_g.link * 1e3, 284.0, 0.5);
  // Direct drive: the bare mechanism's peak exceeds the RE 40's nominal torque but stays within
  // what the 15 A current limit allows, and its RMS is within the nominal (continuous) torque.
  std::printf(
      "direct drive: peak motor %.1f mN m, RMS %.1f mN m (nominal %.0f, current limit %.0f)\n",
      with_g.motor * 1e3, with_g.motor_rms * 1e3, p.motor.nominal_torque * 1e3,
      p.current_limit * p.motor.torque_constant * 1e3);
  EXPECT_LT(with_g.motor, p.current_limit * p.motor.torque_constant);
  EXPECT_LT(with_g.motor_rms, p.motor.nominal_torque);
}

TEST(Sizing, LegPayloadGearIsTheSmallestCatalogueRatioWithinNominalTorque) {
  const Parameters<double> leg = leg_payload_parameters<double>();
  Parameters<double> direct = default_parameters<double>();
  direct.payload = leg.payload;
  const Peaks d = peaks_along_paper_trajectory(direct);
  std::printf("leg payload, direct drive: peak link %.3f N m, motor %.3f N m (nominal %.3f)\n",
              d.link, d.motor, direct.motor.nominal_torque);
  EXPECT_GT(d.motor, direct.motor.nominal_torque);
  for (std::size_t k = 0; k <= kLegGearOption; ++k) {
    Parameters<double> p = direct;
    for (Drive<double>& dr : p.drive) {
      dr.gear_ratio = kGp42cOptions[k].ratio;
      dr.gear_efficiency = kGp42cOptions[k].efficiency;
      dr.rotor_inertia += kGp42cOptions[k].inertia;
    }
    const Peaks g = peaks_along_paper_trajectory(p);
    std::printf(
        "  GP 42 C %5.1f:1 eta %.2f: peak motor %.4f N m (%.0f %% of nominal), %.1f rad/s\n",
        kGp42cOptions[k].ratio, kGp42cOptions[k].efficiency, g.motor,
        100 * g.motor / p.motor.nominal_torque, g.motor_speed);
    if (k < kLegGearOption) {
      EXPECT_GT(g.motor, p.motor.nominal_torque) << "a smaller ratio would do";
    } else {
      EXPECT_LE(g.motor, p.motor.nominal_torque);
      EXPECT_LE(g.motor, p.current_limit * p.motor.torque_constant);
      EXPECT_LT(g.motor_speed, p.motor.no_load_speed / 2);
      EXPECT_TRUE(identical_drive(p, leg));
    }
  }
}

}  // namespace
}  // namespace hip::model
