// firmware/model/params_toml.hpp: the host side's way to the model parameters: load a
// Parameters<double> from a TOML file (toml++) and write one back. Host-only (library
// hip_model_toml); the firmware core never includes this and gets default_parameters() compiled in.
//
// File layout (config/default.toml is the complete example; every key is optional and a missing
// key keeps its value from default_parameters<double>(), so a file may override only a payload):
//   supply_voltage, current_limit (top level, V and A), gravity = [x, y, z] (m/s^2, base frame)
//   [geometry]     l1 l2 l3 l4 width thickness density                       (m, kg/m^3)
//                  fixed: the derivation of the compiled-in bodies, which the model does not
//                  read; a value other than default_parameters()'s is refused (params_toml.cpp)
//   [proximal_1..3] [distal_1..3] [platform] [payload]
//                  mass (kg), com = [x, y, z] (m, body frame),
//                  inertia = [[xx, xy, xz], [yx, yy, yz], [zx, zy, zz]] (kg m^2, about the com,
//                  body frame); the body frames are body_frames.hpp's: proximal i
//                  [N_i, P_i, N_i x P_i] with paper eq. 2's N_i (e_x, e_y, +e_z), distal i
//                  [P_i, S_i, P_i x S_i], platform and payload R(q), all with origin O
//   [drive_1..3]   rotor_inertia gear_ratio gear_efficiency viscous coulomb  (motor side)
//   [motor]        resistance inductance torque_constant nominal_current nominal_torque
//                  stall_torque no_load_speed (rad/s) no_load_current nominal_voltage
//                  thermal_time_constant_winding
//   [encoder]      counts_per_turn (integer), absolute (true/false: false, incremental, starts the
//                  controller in homing required; parameters.hpp Encoder)
//   [gains]        feedforward (true/false), kp ki kd derivative_cutoff (arrays of 3: motors 1-3,
//                  motor-shaft N m/rad, N m/(rad s), N m s/rad, Hz): the rig's tuned PID gains;
//                  all or none (none: the controller derives them from the bandwidth), ranges
//                  in parameter_checks.hpp / gain_bounds.hpp
//   [stops]        lower upper (arrays of 3, rad, link side, lower < upper) stiffness damping
//   [homing]       method (integer: -1, -2, -3, -4, 37) switch_speed zero_speed acceleration
//                  current_threshold axis_timeout stop_tolerance index_angle (array of 3)
//                  (homing_parameters.hpp; parse_homing_parameters; the Parameters loader
//                  accepts the two tables and checks them, but leaves them out of Parameters)
// Errors throw std::runtime_error with one line "<file>: <key>: <problem>" (or
// "<file>:<line>:<column>: ..." for a TOML syntax error): missing or unreadable file, syntax
// error, a control byte (TOML allows only tab and line ends), wrong type, unknown key, a
// [geometry] value other than the fixed one, non-finite number, non-positive mass or length,
// inertia that is not symmetric or not positive definite, efficiency outside (0, 1].
#pragma once

#include <string>

#include "firmware/model/homing_parameters.hpp"
#include "firmware/model/parameters.hpp"

namespace hip::model {

Parameters<double> load_parameters(const std::string& path);

// Parses TOML text; `source_name` stands in for the file name in error messages.
Parameters<double> parse_parameters(const std::string& text, const std::string& source_name);

// Every parameter as TOML, doubles in shortest round-trip form: load(to_toml(p)) == p exactly.
std::string to_toml(const Parameters<double>& p);

// The [stops] and [homing] tables of a parameter file (defaults for what is missing); errors as
// above.
HomingParameters<double> load_homing_parameters(const std::string& path);
HomingParameters<double> parse_homing_parameters(const std::string& text,
                                                 const std::string& source_name);

// The [gains] table of `g` (its header line included), as to_toml writes it.
std::string gains_toml(const TunedGains<double>& g);

// Exact equality of every field (used by the round-trip tests and the host tools).
bool identical(const Parameters<double>& a, const Parameters<double>& b);

}  // namespace hip::model
