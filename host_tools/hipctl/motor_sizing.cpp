// host_tools/hipctl/motor_sizing.cpp: see motor_sizing.hpp.
#include "host_tools/hipctl/motor_sizing.hpp"

#include <fmt/core.h>

#include <cmath>

#include "firmware/model/default_parameters.hpp"
#include "firmware/model/dynamics.hpp"
#include "firmware/model/jacobian.hpp"
#include "firmware/model/kinematics.hpp"
#include "host_tools/hipctl/cli_error.hpp"

namespace hip::tools {

std::string MotorLoad::limiting() const {
  if (!peak_ok) return "peak torque over the current limit";
  if (!thermal_ok) return "RMS torque over nominal (thermal)";
  if (!headroom_ok) return "peak over nominal (no feedback headroom)";
  if (!speed_ok) return "speed over no-load speed";
  if (!voltage_ok) return "needs more than the supply voltage";
  return "ok";
}

SizingCase size_case(const model::Parameters<double>& p_in, const std::vector<QSample>& traj,
                     double ratio, double efficiency, double added_inertia, std::string name) {
  model::Parameters<double> p = p_in;
  for (auto& d : p.drive) {
    d.gear_ratio = ratio;
    d.gear_efficiency = efficiency;
    d.rotor_inertia += added_inertia;
  }
  const auto& m = p.motor;
  const double torque_limit = std::min(m.torque_constant * p.current_limit, m.stall_torque);
  SizingCase c;
  c.ratio = ratio;
  c.efficiency = efficiency;
  c.added_inertia = added_inertia;
  c.name = std::move(name);
  model::Vec3<double> sum_sq = model::Vec3<double>::Zero();
  for (const QSample& s : traj) {
    const auto ik = model::inverse_kinematics(s.q);
    if (ik.status != model::KinStatus::kOk) {
      throw BadInput(fmt::format("trajectory at t = {:g} s: pose ({:g}, {:g}, {:g}) rad is {}", s.t,
                                 s.q(0), s.q(1), s.q(2), model::kin_status_name(ik.status)));
    }
    const auto td = model::theta_rate(ik.theta, s.q, s.qdot);
    const auto tdd = model::theta_accel(ik.theta, s.q, s.qdot, s.qddot);
    const auto tau = model::motor_torques(p, ik.theta, s.q, td, tdd);
    for (int i = 0; i < 3; ++i) {
      MotorLoad& ml = c.motors[static_cast<std::size_t>(i)];
      const double omega = ratio * td(i);
      const double volts = m.resistance * tau(i) / m.torque_constant + m.torque_constant * omega;
      ml.peak_torque = std::max(ml.peak_torque, std::abs(tau(i)));
      ml.peak_speed = std::max(ml.peak_speed, std::abs(omega));
      ml.peak_voltage = std::max(ml.peak_voltage, std::abs(volts));
      sum_sq(i) += tau(i) * tau(i);
    }
  }
  for (int i = 0; i < 3; ++i) {
    MotorLoad& ml = c.motors[static_cast<std::size_t>(i)];
    ml.rms_torque = traj.empty() ? 0 : std::sqrt(sum_sq(i) / static_cast<double>(traj.size()));
    ml.peak_ok = ml.peak_torque <= torque_limit;
    ml.thermal_ok = ml.rms_torque <= m.nominal_torque;
    ml.headroom_ok = ml.peak_torque <= m.nominal_torque;
    ml.speed_ok = ml.peak_speed <= m.no_load_speed;
    ml.voltage_ok = ml.peak_voltage <= p.supply_voltage;
  }
  return c;
}

std::vector<SizingCase> size_all(const model::Parameters<double>& p,
                                 const std::vector<QSample>& traj) {
  // The candidates replace the transmission, so start from the rotor alone: a parameter file
  // that already carries a catalogue gearhead (config/leg_payload.toml) has its inertia in
  // rotor_inertia, which would otherwise count twice.
  std::vector<SizingCase> out;
  model::Parameters<double> base = p;
  for (auto& d : base.drive) {
    for (const auto& g : model::kGp42cOptions) {
      if (d.gear_ratio == g.ratio) d.rotor_inertia -= g.inertia;
    }
  }
  const auto& d0 = p.drive[0];
  out.push_back(size_case(p, traj, d0.gear_ratio, d0.gear_efficiency, 0.0,
                          fmt::format("as configured {:g}:1", d0.gear_ratio)));
  out.push_back(size_case(base, traj, 1.0, 1.0, 0.0, "direct drive 1:1"));
  for (const auto& g : model::kGp42cOptions) {
    out.push_back(size_case(base, traj, g.ratio, g.efficiency, g.inertia,
                            fmt::format("GP 42 C {:g}:1", g.ratio)));
  }
  return out;
}

}  // namespace hip::tools
