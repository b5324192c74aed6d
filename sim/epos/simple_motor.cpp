// sim/epos/simple_motor.cpp: rotor inertia + viscous friction, exact for piecewise-constant
// current: w(t) = w_inf + (w0 - w_inf) exp(-t/tau), tau = J/b, w_inf = (kt i - tau_load)/b.
#include "sim/epos/simple_motor.hpp"

#include <algorithm>
#include <cmath>

namespace hip::sim::epos {

std::int32_t SimpleMotor::counts_at(double angle) const noexcept {
  const double counts = std::floor(angle * p_.counts_per_turn / 6.283185307179586);
  // The counter wraps modulo 2^32 like the drive's hardware counter.
  return static_cast<std::int32_t>(
      static_cast<std::uint32_t>(static_cast<std::uint64_t>(static_cast<std::int64_t>(counts))));
}

MotorFeedback SimpleMotor::feedback() const noexcept {
  MotorFeedback fb;
  fb.current_A = current_;
  fb.velocity_rad_s = velocity_;
  fb.encoder_counts = counts_at(angle_);
  fb.index_pulses = index_.pulses();
  fb.index_counts = index_.latched();
  fb.encoder_ok = true;
  fb.supply_voltage_V = p_.supply_voltage;
  return fb;
}

void SimpleMotor::advance(const MotorCommand& cmd, double dt) noexcept {
  const double ke = p_.torque_constant;
  if (cmd.power_stage_enabled) {
    const double i_hi = (p_.supply_voltage - ke * velocity_) / p_.resistance;
    const double i_lo = (-p_.supply_voltage - ke * velocity_) / p_.resistance;
    current_ = std::clamp(cmd.current_demand_A, std::min(i_lo, i_hi), std::max(i_lo, i_hi));
  } else {
    current_ = 0.0;
  }
  const double torque = p_.torque_constant * current_ - load_torque_;
  if (p_.viscous > 0.0) {
    const double tau = p_.rotor_inertia / p_.viscous;
    const double w_inf = torque / p_.viscous;
    const double decay = std::exp(-dt / tau);
    angle_ += w_inf * dt + (velocity_ - w_inf) * tau * (1.0 - decay);
    velocity_ = w_inf + (velocity_ - w_inf) * decay;
  } else {
    const double a = torque / p_.rotor_inertia;
    angle_ += velocity_ * dt + 0.5 * a * dt * dt;
    velocity_ += a * dt;
  }
  index_.update(angle_, [this](double a) { return counts_at(a); });
}

}  // namespace hip::sim::epos
