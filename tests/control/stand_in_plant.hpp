// tests/control/stand_in_plant.hpp: a quick stand-in plant for the control tests, built from the
// model's own dynamics (the real plant, on a physics engine, is sim/plant's). Rigid mechanism
// plus rotors: (Mass + n^2 J_r) thetaddot = n eta (tau_m - friction) - bias(theta, q, thetadot),
// integrated with semi-implicit Euler in sub-steps; q follows by forward kinematics seeded with
// the last q. The encoder quantises the motor angle to counts_per_turn. A mass scale lets a test
// run the plant with masses different from the controller's model.
#pragma once

#include <cmath>

#include "firmware/control/controller_io.hpp"
#include "firmware/model/dynamics.hpp"
#include "firmware/model/kinematics.hpp"

namespace hip::control::test {

class StandInPlant {
 public:
  using V = model::Vec3<double>;
  explicit StandInPlant(const model::Parameters<double>& p, double mass_scale = 1.0) : p_(p) {
    auto scale = [&](model::RigidBody<double>& b) {
      b.mass *= mass_scale;
      b.inertia *= mass_scale;
    };
    for (auto& b : p_.proximal) scale(b);
    for (auto& b : p_.distal) scale(b);
    scale(p_.platform);
    scale(p_.payload);
  }

  void set_pose(const V& q) {
    q_ = q;
    theta_ = model::inverse_kinematics(q).theta;
    thetadot_.setZero();
  }

  // Applies motor-shaft torques for dt seconds.
  void advance(const std::array<double, 3>& tau_motor, double dt, int substeps = 10) {
    const double h = dt / substeps;
    for (int k = 0; k < substeps; ++k) {
      const model::Mat3<double> m = model::mass_matrix_with_rotors(p_, theta_, q_);
      V drive;
      for (int i = 0; i < 3; ++i) {
        const auto& d = p_.drive[static_cast<std::size_t>(i)];
        const double w = d.gear_ratio * thetadot_[i];
        const double fric = d.viscous * w + d.coulomb * std::tanh(w / 0.01);  // smooth Coulomb
        const double net = tau_motor[static_cast<std::size_t>(i)] - fric;
        const double eta = net * thetadot_[i] >= 0 ? d.gear_efficiency : 1.0 / d.gear_efficiency;
        drive[i] = d.gear_ratio * eta * net;
      }
      const V rhs = drive - model::bias_torques(p_, theta_, q_, thetadot_);
      const V acc = m.llt().solve(rhs);
      thetadot_ += h * acc;
      theta_ += h * thetadot_;
      const auto fk = model::forward_kinematics(theta_, q_, 20);
      q_ = fk.q;
    }
  }

  // A drive in quick stop active holds its motor at rest (its own speed loop, EPOS4 605A = 6).
  void brake() { thetadot_.setZero(); }

  // Joint-side theta as the master would report it: the motor encoder's count, divided back.
  double measured_theta(int i) const {
    const auto& d = p_.drive[static_cast<std::size_t>(i)];
    const double count = 2 * M_PI / p_.encoder.counts_per_turn;
    return std::round(theta_[i] * d.gear_ratio / count) * count / d.gear_ratio;
  }

  // Fills the feedback half of a controller input: healthy, enabled drives.
  void feedback(ControllerInput<double>& in, bool enabled) const {
    in.drives_configured = true;
    for (int i = 0; i < 3; ++i) {
      auto& a = in.axis[static_cast<std::size_t>(i)];
      a.theta = measured_theta(i);
      a.fresh = true;
      a.drive = enabled ? DriveStatus::kEnabled : DriveStatus::kDisabled;
      a.statusword = enabled ? 0x0237 : 0x0240;
      a.heartbeat_ok = true;
      a.emcy_code = 0;
    }
  }

  const V& q() const { return q_; }
  const V& theta() const { return theta_; }
  const V& thetadot() const { return thetadot_; }

 private:
  model::Parameters<double> p_;
  V q_ = V::Zero(), theta_ = V::Zero(), thetadot_ = V::Zero();
};

}  // namespace hip::control::test
