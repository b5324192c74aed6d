// sim/epos/simple_motor.hpp: the motor epos-sim attaches to a drive when no plant is attached: a
// rotor inertia with viscous friction (J dw/dt = kt i - b w - tau_load), the current limited by
// the voltage the bridge can apply (|R i + ke w| <= supply), and a quadrature encoder.
// Defaults: maxon RE 40 24 V winding (rotor 142 g cm^2, kt 30.2 mNm/A, R 0.299 Ohm); the viscous
// coefficient reproduces the no-load current (137 mA at 7580 rpm: b = kt I0 / w0). The electrical
// time constant (L/R = 0.27 ms) is left to the drive's averaged current loop (motion_cascade.hpp).
// The mechanical ODE is integrated exactly for a constant current over the step. The encoder has
// an index pulse at angle index_angle (encoder_index.hpp) for the index homing methods.
#pragma once

#include <cstdint>

#include "sim/epos/encoder_index.hpp"
#include "sim/epos/motor_seam.hpp"

namespace hip::sim::epos {

struct SimpleMotorParams {
  double rotor_inertia = 142e-7;                                          // kg m^2
  double viscous = 0.137 * 0.0302 / (7580.0 * 6.283185307179586 / 60.0);  // N m s/rad
  double torque_constant = 0.0302;      // N m/A (= back-EMF constant, V s/rad)
  double resistance = 0.299;            // Ohm
  double supply_voltage = 24.0;         // V
  std::int32_t counts_per_turn = 2000;  // quadrature counts: 4 x the EPOS4 default 3010:01 = 500
  double index_angle = 0.0;             // rad, where the encoder's index pulse is
};

class SimpleMotor {
 public:
  explicit SimpleMotor(SimpleMotorParams p = {}) : p_(p), index_(p.index_angle) {
    index_.reset(angle_);
  }

  MotorFeedback feedback() const noexcept;
  // Advances by dt seconds under the command (held constant over the step).
  void advance(const MotorCommand& cmd, double dt) noexcept;

  // The drive's configured resolution (Epos4Drive::encoder_counts_per_turn()).
  void set_counts_per_turn(std::int32_t cpt) noexcept { p_.counts_per_turn = cpt; }
  void set_load_torque(double tau) noexcept { load_torque_ = tau; }
  void set_state(double angle_rad, double velocity_rad_s) noexcept {
    angle_ = angle_rad;
    velocity_ = velocity_rad_s;
    index_.reset(angle_);
  }
  double angle_rad() const noexcept { return angle_; }
  double velocity_rad_s() const noexcept { return velocity_; }
  double current_A() const noexcept { return current_; }
  const SimpleMotorParams& params() const noexcept { return p_; }

 private:
  std::int32_t counts_at(double angle) const noexcept;

  SimpleMotorParams p_;
  double angle_ = 0.0;
  double velocity_ = 0.0;
  double current_ = 0.0;
  double load_torque_ = 0.0;
  EncoderIndex index_;
};

}  // namespace hip::sim::epos
