// sim/plant/dc_motor.cpp: the exact piecewise-exponential solution of the averaged current loop
// described in dc_motor.hpp.
#include "sim/plant/dc_motor.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace hip::sim {

DcMotorParameters dc_motor_parameters(const model::Parameters<double>& p) {
  DcMotorParameters m;
  m.resistance = p.motor.resistance;
  m.inductance = p.motor.inductance;
  m.torque_constant = p.motor.torque_constant;
  m.supply_voltage = p.supply_voltage;
  m.current_limit = p.current_limit;
  return m;
}

DcMotor::DcMotor(const DcMotorParameters& p) : p_(p) {
  if (!(p.resistance > 0.0) || !(p.inductance > 0.0) || !(p.torque_constant > 0.0) ||
      !(p.supply_voltage > 0.0) || !(p.current_limit >= 0.0) ||
      !(p.current_loop_time_constant > 0.0))
    throw std::invalid_argument(
        "dc motor: resistance, inductance, torque constant, supply voltage and current-loop time "
        "constant must be positive");
}

double DcMotor::advance(const MotorCommand& command, double omega, double dt) {
  const double r = p_.resistance, l = p_.inductance, k = p_.torque_constant;
  const double v_max = p_.supply_voltage, tau = p_.current_loop_time_constant;
  if (!command.power_stage_enabled) {
    current_ = 0.0;
    voltage_ = k * omega;  // open terminals show the back-EMF
    saturated_ = false;
    return 0.0;
  }
  const double i_d = std::clamp(command.current_demand_A, -p_.current_limit, p_.current_limit);
  const double a = l / tau;
  const double v_hold = r * i_d + k * omega;  // the voltage that holds i_d
  // The loop's voltage request at current i: v_hold + (r - a) (i - i_d).
  const auto v_request = [&](double i) { return v_hold + (r - a) * (i - i_d); };
  const double inf = std::numeric_limits<double>::infinity();

  double i = current_;
  double charge = 0.0;
  double remaining = dt;
  bool sat = std::abs(v_request(i)) > v_max;
  double v_lim = std::copysign(v_max, sat ? v_request(i) : v_hold);
  // Each regime is entered at most once per step with omega and i_d held, so three segments
  // cover every case; the bound only guards against rounding at a regime boundary.
  for (int segment = 0; segment < 3 && remaining > 0.0; ++segment) {
    double t_seg = remaining;
    if (!sat) {
      // i(t) = i_d + d0 e^{-t/tau}; the request moves monotonically to v_hold.
      const double d0 = i - i_d;
      if (std::abs(v_hold) > v_max && d0 != 0.0 && r != a) {
        v_lim = std::copysign(v_max, v_hold);
        const double d_switch = (v_lim - v_hold) / (r - a);
        const double ratio = d_switch / d0;
        const double t_switch = ratio > 0.0 && ratio <= 1.0 ? -tau * std::log(ratio) : inf;
        t_seg = std::min(remaining, t_switch);
      }
      const double e = std::exp(-t_seg / tau);
      charge += i_d * t_seg + d0 * tau * (1.0 - e);
      i = i_d + d0 * e;
    } else {
      // Full bridge voltage: i(t) = i_ss + (i0 - i_ss) e^{-t R/L}, until the request comes back
      // inside the supply (i reaches i_back) or the step ends.
      const double lambda = r / l;
      const double i_ss = (v_lim - k * omega) / r;
      const double d0 = i - i_ss;
      if (r != a && d0 != 0.0) {
        const double i_back = i_d + (v_lim - v_hold) / (r - a);
        const double ratio = (i_back - i_ss) / d0;
        const double t_switch = ratio > 0.0 && ratio <= 1.0 ? -std::log(ratio) / lambda : inf;
        t_seg = std::min(remaining, t_switch);
      }
      const double e = std::exp(-lambda * t_seg);
      charge += i_ss * t_seg + d0 * (1.0 - e) / lambda;
      i = i_ss + d0 * e;
    }
    remaining -= t_seg;
    if (remaining > 0.0) sat = !sat;
  }
  charge += i * remaining;  // only a rounding remainder can be left here
  current_ = i;
  saturated_ = sat;
  voltage_ = sat ? v_lim : std::clamp(v_request(i), -v_max, v_max);
  return dt > 0.0 ? charge / dt : i;
}

}  // namespace hip::sim
