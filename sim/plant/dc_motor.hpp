// sim/plant/dc_motor.hpp: the winding of one brushed DC motor (maxon RE 40, 24 V winding by
// default) under the EPOS4's current loop, fed from a fixed supply.
//
//   L di/dt = V - R i - k_e omega,   tau_motor = k_t i   (SI: k_e = k_t)
//
// The drive side (sim/epos/motor_seam.hpp) asks for a current. The EPOS4 runs its current loop at
// 25 kHz, much faster than the plant's 0.1 ms exchange step, so the loop is averaged: while the
// bridge has voltage to spare, the current follows the demand as a first-order lag with the
// closed-loop time constant tau_cl (the loop commands V = R i + k_e omega + L (i_d - i) / tau_cl);
// the bridge can apply at most +-V_supply (PWM at full duty), so when the commanded V would exceed
// it the winding runs on its own L/R dynamics at V = +-V_supply. That is what makes speed and
// torque saturate like a real 24 V system: the achievable steady current is
// (V_supply - k_e omega) / R, the no-load speed (V_supply - R i_0) / k_e. Within one exchange step
// the shaft speed is held; the solution over the step is exact (piecewise exponential, with the
// switch between the two regimes located analytically), and advance() returns the mean current,
// whose k_t multiple is the exact torque impulse of the step. Not modelled: PWM ripple, the drive's
// I^2 t thermal current derating, brush voltage drop, winding temperature (R constant).
// With the power stage off the bridges are open and no current flows (the inductive tail through
// the freewheeling diodes, ~L/R = 0.27 ms, is neglected).
#pragma once

#include "firmware/model/parameters.hpp"
#include "sim/epos/motor_seam.hpp"

namespace hip::sim {

struct DcMotorParameters {
  double resistance = 0.299;         // Ohm, terminal
  double inductance = 0.08e-3;       // H, terminal
  double torque_constant = 30.2e-3;  // N m/A = V s/rad
  double supply_voltage = 24.0;      // V, the most the bridge can apply
  double current_limit = 10.0;       // A, the drive's output current limit (3001:02)
  // s, closed-loop time constant of the EPOS4 current loop (unverified: maxon quotes no figure;
  // 0.1 ms is a ~1.6 kHz bandwidth, typical of a 25 kHz PI loop after auto-tuning).
  double current_loop_time_constant = 0.1e-3;
};

// The winding parameters of Parameters (motor, supply, drive current limit).
DcMotorParameters dc_motor_parameters(const model::Parameters<double>& p);

class DcMotor {
 public:
  explicit DcMotor(const DcMotorParameters& p);

  // Advances the winding current over dt with the shaft speed omega (rad/s, motor side) held,
  // under the drive's command. Returns the mean current over the interval (A).
  double advance(const MotorCommand& command, double omega, double dt);

  double current() const { return current_; }    // A, at the end of the last advance
  double voltage() const { return voltage_; }    // V, terminal voltage at the end of it
  bool saturated() const { return saturated_; }  // the bridge ran out of voltage
  const DcMotorParameters& parameters() const { return p_; }
  void reset() {
    current_ = voltage_ = 0.0;
    saturated_ = false;
  }

 private:
  DcMotorParameters p_;
  double current_ = 0.0;
  double voltage_ = 0.0;
  bool saturated_ = false;
};

}  // namespace hip::sim
