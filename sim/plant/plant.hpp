// sim/plant/plant.hpp: the simulated hip joint as the three EPOS4 drives see it: the multibody
// mechanism (mechanism.hpp), one DC motor (dc_motor.hpp) and one quadrature encoder (encoder.hpp)
// per axis, advanced together in exchange steps of dt (0.1 ms in lockstep).
//
// One step(dt, commands): the motor speeds at the start of the step go into the winding model,
// which returns each winding's mean current over the step; k_t times that is the step's motor
// shaft torque, which the mechanism passes through the gear to the proximal pin. The encoders then
// follow the motor angles (theta_motor = N theta). The back-EMF coupling lags by one exchange step.
//
// Multirate coupling (why: speed; bench_plant measures it). A constrained Simbody evaluation is
// costly on this mechanism (mechanism.hpp): stepping the mechanism at every 0.1 ms exchange runs
// slower than real time, stepping it once per interval with the Nystrom-form RK4 on Simbody's
// tree operators in the motor coordinates (mechanism_integrators.cpp) well faster. The
// mechanism's own time scales are milliseconds and up (the winding's 0.27 ms is solved exactly
// at every step), so the mechanism advances in intervals of mechanics_interval (default 1 ms,
// the SYNC period): one RK4 step per interval (PlantOptions::integrator, max_step) with the loops
// projected, under the interval's mean motor torque, which carries the interval's torque impulse
// exactly. Inside an interval the motor angles and speeds the drives read are the prediction
// theta0 + thetadot0 s + thetaddot0 s^2 / 2 from the interval's start (the acceleration there
// from the integrator's last stage); at each interval's end they are Simbody's. close_interval()
// ends an interval early: the runners end one at every SYNC (lockstep: every 1 ms anyway; real
// time: the SYNC's arrival, with a longer mechanics_interval as the fallback when SYNCs are late or
// absent). Checked against integrating at every 0.1 ms step under SYNC-stepped current demands:
// within one encoder count (tests/plant). mechanics_interval <= dt integrates at every step.
//
// Gear (ratio N, efficiency eta, theta_motor = N theta): the efficiency acts in the direction the
// power flows: tau_link = N eta tau_motor while the motor drives (tau_motor omega_motor > 0),
// N tau_motor / eta while the load drives the motor (braking), blended as
// N tau_motor eta^(sign(tau_motor) tanh(omega_motor / omega_s)) so that the switch is continuous
// and a load held at standstill sees N tau_motor (within a real gear's static band); shaft
// friction always takes power from the load: N f / eta on the link. Both are evaluated inside the
// integrator from the actual speeds (gear_force.hpp). The rotor inertia is reflected as
// N^2 J_rotor (its kinetic energy).
// Holding brake (Parameters::brake, when fitted): each motor shaft's brake follows its drive's
// brake output (set_brake_output) after the engage / release time. While all three hold and the
// mechanism is at rest, the mechanism is locked (not integrated: the three proximal links fix the
// platform) as long as every motor's static torque demand, the torque that holds the mechanism
// against gravity at the pose minus the motor's own torque, stays within the holding torque;
// otherwise each holding brake acts with stiction: it supplies the torque that stops its shaft
// within one mechanics interval as long as that is within the holding torque (so a held shaft
// does not creep, and all three at rest lock), and slips at the holding torque against the motion
// beyond it (kinetic friction; brake_torques in plant.cpp). The holding torque comes from the
// mechanism's own dynamics, never the firmware model's: the plant is the world the model is
// checked against.
// Same inputs give bit-identical outputs: nothing depends on wall time, threads or uninitialised
// memory. step_torque(dt, tau) bypasses the windings and applies motor shaft torques directly
// (the tests feed the model's inverse dynamics this way).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "firmware/model/parameters.hpp"
#include "sim/epos/motor_seam.hpp"
#include "sim/plant/dc_motor.hpp"
#include "sim/plant/encoder.hpp"
#include "sim/plant/mechanism.hpp"

namespace hip::sim {

struct PlantOptions {
  double accuracy = 1e-6;  // RK-Merson's accuracy (integrator merson only; mechanism.hpp)
  // rad: projection when the loops are off by more (mechanism_integrators.cpp)
  double constraint_tolerance = 1e-9;
  bool gravity = true;
  bool friction = true;  // Parameters::drive viscous and Coulomb terms
  // rad/s at the link (N times that at the motor): the tanh regularisation of Coulomb friction
  // and of the gear's power-flow switch (friction.hpp, gear_force.hpp).
  double friction_smoothing_speed = 0.1;
  double current_loop_time_constant = 0.1e-3;          // s (dc_motor.hpp)
  std::array<std::int32_t, 3> encoder_index_offset{};  // counts at theta = 0 (power-up)
  std::array<double, 3> encoder_index_angle{};  // rad, motor side: the index pulses (encoder.hpp)
  PinStops stops{};  // the proximal links' mechanical stops, off by default (pin_stop.hpp)
  double mechanics_interval = 1e-3;  // s, see above; <= dt: every exchange step
  // How the mechanism integrates each interval, and its longest fixed step (mechanism.hpp; why
  // this one: mechanism_integrators.cpp).
  MechanismIntegrator integrator = MechanismIntegrator::rkn4_reduced;
  double max_step = 1e-3;  // s
};

struct PlantEnergy {
  double kinetic = 0.0;    // J, links, platform, payload and rotors
  double potential = 0.0;  // J, gravity
  double magnetic = 0.0;   // J, 1/2 L i^2 of the windings
};

class Plant {
 public:
  using Vec3 = Eigen::Vector3d;

  explicit Plant(const model::Parameters<double>& p, const PlantOptions& options = {});

  // Starts at platform pose q with rates qdot, time 0, windings without current, encoders at
  // their index offsets plus the counts of the motor angles. Throws std::invalid_argument naming
  // the problem for a pose the mechanism cannot take.
  void reset(const Vec3& q, const Vec3& qdot = Vec3::Zero());

  // Advances by dt under the drives' current-loop commands (motor_seam.hpp).
  void step(double dt, const std::array<MotorCommand, 3>& commands);
  // Advances by dt with the given motor shaft torques (N m, motor side) instead of the windings.
  void step_torque(double dt, const Vec3& motor_torques);
  // Ends the current mechanics interval now (no-op at its start): the mechanism integrates what
  // has elapsed of it, so q() is the pose at this instant. The runners call it at every SYNC: the
  // drives change their torque at the SYNC (synchronous RPDOs), so intervals phase-locked to it
  // each carry one torque demand, as the real mechanism sees it, and the pose the tracking error
  // pairs with a cycle is the one at that cycle's SYNC, not up to an interval older.
  void close_interval();

  // The drive's holding-brake output for `axis`: engaged (true) or released, at the plant's time.
  void set_brake_output(int axis, bool engaged);
  bool brake_holding(
      int axis) const;  // the brake holds (fitted, engaged and its engage time passed)
  bool locked() const { return locked_; }  // all brakes hold the mechanism at rest

  // What drive `axis` (0..2) reads from its motor: current, speed, encoder counts, encoder fault,
  // supply voltage.
  MotorFeedback feedback(int axis) const;
  // The drives latch their encoders at SYNC (6064 position actual); latched counts via encoder(i).
  void latch_encoders() {
    for (auto& e : encoders_) e.latch();
  }
  QuadratureEncoder& encoder(int axis) { return encoders_[static_cast<std::size_t>(axis)]; }
  const QuadratureEncoder& encoder(int axis) const {
    return encoders_[static_cast<std::size_t>(axis)];
  }
  const DcMotor& motor(int axis) const { return motors_[static_cast<std::size_t>(axis)]; }

  double time() const { return mechanism_.time() + elapsed_ + locked_time_; }
  Vec3 motor_angles() const;                                 // rad, motor side
  Vec3 motor_velocities() const;                             // rad/s, motor side
  Vec3 motor_currents() const;                               // A, at the end of the last step
  Vec3 motor_torques() const { return last_motor_torque_; }  // N m, mean of the last step
  Vec3 theta() const;      // rad, link side (predicted inside a mechanics interval)
  Vec3 theta_dot() const;  // rad/s, link side (likewise)
  // Platform pose, loop closure and energies: at the end of the last mechanics interval.
  Vec3 q() const { return mechanism_.q(); }
  double loop_closure_error() const { return mechanism_.loop_closure_error(); }
  PlantEnergy energy() const;
  const Mechanism& mechanism() const { return mechanism_; }
  const model::Parameters<double>& parameters() const { return params_; }

 private:
  void update_encoders();
  void advance(double dt, const Vec3& motor_torques);
  void start_interval();
  // Motor shaft torques that hold the mechanism still at its current pose (gravity through the
  // gear), from the mechanism itself.
  Vec3 holding_torques() const;
  // The link accelerations at the present state as an affine map of the motor torques,
  // a(tau) = a0 + K tau, from the mechanism itself (four evaluations).
  struct AccelerationMap {
    Vec3 a0 = Vec3::Zero();
    Eigen::Matrix3d k = Eigen::Matrix3d::Zero();
  };
  AccelerationMap acceleration_map() const;
  bool lock_holds(const Vec3& motor_torques) const;
  // The holding brakes' torques on the motor shafts this step (stiction, see the header).
  Vec3 brake_torques(const Vec3& motor_torques);

  model::Parameters<double> params_;
  PlantOptions options_;
  Mechanism mechanism_;
  std::array<DcMotor, 3> motors_;
  std::array<QuadratureEncoder, 3> encoders_;
  Vec3 last_motor_torque_ = Vec3::Zero();
  // The current mechanics interval: elapsed time, accumulated link torque impulse, and the state
  // at its start that the prediction extrapolates.
  double elapsed_ = 0.0;
  Vec3 impulse_ = Vec3::Zero();
  Vec3 theta0_ = Vec3::Zero(), theta_dot0_ = Vec3::Zero(), theta_ddot0_ = Vec3::Zero();
  // Holding brake: the output per axis and when it last changed (plant time), the lock, and the
  // time spent locked (the mechanism's own clock stands still then).
  Vec3 hold_torque_ = Vec3::Zero();  // holding_torques() at the lock's pose
  std::array<bool, 3> brake_output_{true, true, true};
  std::array<double, 3> brake_changed_{};
  bool locked_ = false;
  double locked_time_ = 0.0;
  // The mechanism's accelerations at the interval's start state, a0 + K tau (brake_torques).
  AccelerationMap brake_map_{};
  bool brake_map_valid_ = false;
};

}  // namespace hip::sim
