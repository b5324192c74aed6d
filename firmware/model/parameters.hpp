// firmware/model/parameters.hpp: every physical parameter of the hip joint in one struct, SI
// units, templated on the scalar (double on the host, float on the Cortex-M4F).
// The shape of the struct is shared by the model, the simulator's plant, the TOML loader and the
// host tools; the defaults and their derivations (paper Table 1 and section 5, maxon RE 40
// datasheet) live in default_parameters.hpp.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>

namespace hip::model {

template <typename S>
using Vec3 = Eigen::Matrix<S, 3, 1>;
template <typename S>
using Mat3 = Eigen::Matrix<S, 3, 3>;

// A 3x3 matrix from its rows, element by element. Used instead of Eigen's comma initializer
// (m << a, b, ...), which GCC leaves out of line for 3x3 floats on the MCU: a call per element
// in the control cycle. The same values, so the same results in double. Called as rows3<S>(...).
template <typename S>
inline Mat3<S> rows3(S a00, S a01, S a02, S a10, S a11, S a12, S a20, S a21, S a22) noexcept {
  Mat3<S> m;
  m(0, 0) = a00, m(0, 1) = a01, m(0, 2) = a02;
  m(1, 0) = a10, m(1, 1) = a11, m(1, 2) = a12;
  m(2, 0) = a20, m(2, 1) = a21, m(2, 2) = a22;
  return m;
}

// Mass properties of one rigid body, all expressed in the body's own frame, whose origin is the
// centre O the body rotates about; the frames are defined in body_frames.hpp (the proximal
// links' with paper eq. 2's axis N_3 = +e_z).
template <typename S>
struct RigidBody {
  S mass = S(0);                      // kg
  Vec3<S> com = Vec3<S>::Zero();      // m, centre of mass in the body frame
  Mat3<S> inertia = Mat3<S>::Zero();  // kg m^2, about the centre of mass, body frame
};

// Link dimensions (paper section 5 / Table 1). Kinematics of a spherical mechanism needs only
// axis directions; these set the mass properties and the plant's geometry.
template <typename S>
struct Geometry {
  S l1 = S(0);         // m, l_i1
  S l2 = S(0);         // m, l_i2 (= l_i4)
  S l3 = S(0);         // m, l_i3
  S l4 = S(0);         // m, l_i4
  S width = S(0);      // m, cross-section B
  S thickness = S(0);  // m, cross-section T
  S density = S(0);    // kg/m^3 of the link material
};

// One motor's transmission to its proximal link: theta_motor = gear_ratio * theta.
template <typename S>
struct Drive {
  S rotor_inertia = S(0);    // kg m^2, rotor plus coupling, on the motor side
  S gear_ratio = S(1);       // motor turns per link turn (1 = direct drive through the coupling)
  S gear_efficiency = S(1);  // 0 < eta <= 1
  S viscous = S(0);          // N m s/rad, on the motor side
  S coulomb = S(0);          // N m, on the motor side
};

// The DC motor (same type on all three axes).
template <typename S>
struct Motor {
  S resistance = S(0);                     // Ohm, terminal
  S inductance = S(0);                     // H, terminal
  S torque_constant = S(0);                // N m / A (= back-EMF constant in V s/rad)
  S nominal_current = S(0);                // A, max continuous
  S nominal_torque = S(0);                 // N m, max continuous
  S stall_torque = S(0);                   // N m
  S no_load_speed = S(0);                  // rad/s at the nominal voltage
  S no_load_current = S(0);                // A
  S nominal_voltage = S(0);                // V
  S thermal_time_constant_winding = S(0);  // s
};

template <typename S>
struct Encoder {
  int counts_per_turn = 4096;  // quadrature counts per motor turn (1024 CPT x 4)
  // false (the MR encoders): incremental, the count restarts wherever the shaft is at power-up,
  // so the controller starts in homing required (app::offsets_known_at_power_up). true: an
  // absolute encoder whose zero survives power cycles, so the zero offsets hold at power-up.
  bool absolute = false;
};

// An optional holding brake on each motor shaft (a spring-applied brake that the drive's brake
// output releases: EPOS4 "holding brake" digital output function). Engaged whenever its drive is
// not in Operation enabled; the controller waits release_time after the drives enable before it
// moves, and the plant models the lock and its slip above holding_torque.
template <typename S>
struct Brake {
  bool fitted = false;
  S holding_torque = S(0.4);  // N m, static holding torque on the motor side
  S engage_time = S(0.02);    // s from the output engaging to the brake holding
  S release_time = S(0.03);   // s from the output releasing to the shaft running free
};

// One motor's PID gains as the rig's parameters store them (motor-shaft units: kp N m/rad,
// ki N m/(rad s), kd N m s/rad, the rate estimate's cutoff in Hz; control/pid.hpp uses them).
template <typename S>
struct AxisGains {
  S kp = S(0);
  S ki = S(0);
  S kd = S(0);
  S derivative_cutoff_hz = S(0);
};

// The tuned gains of a rig ([gains] in the TOML file). given = false: none stored, the controller
// derives its gains from the bandwidth (gain_bounds.hpp); given = true: these, checked against
// the ranges gain_bounds.hpp states.
template <typename S>
struct TunedGains {
  bool given = false;
  bool feedforward = true;  // computed-torque feedforward on (off: PID alone)
  std::array<AxisGains<S>, 3> axis{};
};

template <typename S>
struct Parameters {
  Geometry<S> geometry{};
  std::array<RigidBody<S>, 3> proximal{};
  std::array<RigidBody<S>, 3> distal{};
  RigidBody<S> platform{};
  RigidBody<S> payload{};  // mass 0 = no payload
  std::array<Drive<S>, 3> drive{};
  Motor<S> motor{};
  Encoder<S> encoder{};
  S supply_voltage = S(24);  // V
  S current_limit = S(0);    // A, the drive's output current limit (EPOS4 3001:02)
  Vec3<S> gravity = Vec3<S>(S(0), S(0), S(-9.81));  // m/s^2 in the base frame
  Brake<S> brake{};
  TunedGains<S> gains{};
};

// The same parameter set in another scalar (the application builds its controller in float on
// the MCU from the double parameters it is configured with).
template <typename T, typename S>
RigidBody<T> cast_body(const RigidBody<S>& b) {
  return RigidBody<T>{T(b.mass), b.com.template cast<T>(), b.inertia.template cast<T>()};
}

template <typename T, typename S>
Parameters<T> cast_parameters(const Parameters<S>& p) {
  // Each field is listed below: a field added to one of these structs must be added here too.
  static_assert(sizeof(Geometry<S>) == 7 * sizeof(S) && sizeof(Drive<S>) == 5 * sizeof(S) &&
                    sizeof(Motor<S>) == 10 * sizeof(S),
                "cast_parameters: a parameter struct changed");
  Parameters<T> r;
  const Geometry<S>& g = p.geometry;
  r.geometry =
      Geometry<T>{T(g.l1), T(g.l2), T(g.l3), T(g.l4), T(g.width), T(g.thickness), T(g.density)};
  for (std::size_t i = 0; i < 3; ++i) {
    r.proximal[i] = cast_body<T>(p.proximal[i]);
    r.distal[i] = cast_body<T>(p.distal[i]);
    const Drive<S>& d = p.drive[i];
    r.drive[i] = Drive<T>{T(d.rotor_inertia), T(d.gear_ratio), T(d.gear_efficiency), T(d.viscous),
                          T(d.coulomb)};
  }
  r.platform = cast_body<T>(p.platform);
  r.payload = cast_body<T>(p.payload);
  const Motor<S>& m = p.motor;
  r.motor = Motor<T>{T(m.resistance),      T(m.inductance),
                     T(m.torque_constant), T(m.nominal_current),
                     T(m.nominal_torque),  T(m.stall_torque),
                     T(m.no_load_speed),   T(m.no_load_current),
                     T(m.nominal_voltage), T(m.thermal_time_constant_winding)};
  r.encoder.counts_per_turn = p.encoder.counts_per_turn;
  r.encoder.absolute = p.encoder.absolute;
  r.supply_voltage = T(p.supply_voltage);
  r.current_limit = T(p.current_limit);
  r.gravity = p.gravity.template cast<T>();
  r.brake = Brake<T>{p.brake.fitted, T(p.brake.holding_torque), T(p.brake.engage_time),
                     T(p.brake.release_time)};
  static_assert(sizeof(AxisGains<S>) == 4 * sizeof(S), "cast_parameters: AxisGains changed");
  r.gains.given = p.gains.given;
  r.gains.feedforward = p.gains.feedforward;
  for (std::size_t i = 0; i < 3; ++i) {
    const AxisGains<S>& a = p.gains.axis[i];
    r.gains.axis[i] = AxisGains<T>{T(a.kp), T(a.ki), T(a.kd), T(a.derivative_cutoff_hz)};
  }
  return r;
}

}  // namespace hip::model
