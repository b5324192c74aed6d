// sim/plant/plant.cpp: one exchange step of motors, mechanism and encoders (plant.hpp).
#include "sim/plant/plant.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hip::sim {
namespace {

// Holding brake (plant.hpp): the motor speed below which all three holding brakes lock the
// mechanism (rad/s, motor side). The brakes' stiction brings the shafts to rest within one
// mechanics interval whenever the holding torque suffices, so a held joint reaches it at once.
constexpr double kLockSpeed = 0.05;
// Projected Gauss-Seidel sweeps for the three brakes' torques (they couple through the
// mechanism's inertia; the map is symmetric positive definite in the motor coordinates, so the
// sweeps converge; eight leave a residual far below the holding torque's resolution).
constexpr int kBrakeSweeps = 8;

MechanismOptions mechanism_options(const model::Parameters<double>& p, const PlantOptions& o) {
  MechanismOptions m;
  m.integrator = o.integrator;
  m.max_step = o.max_step;
  m.accuracy = o.accuracy;
  m.constraint_tolerance = o.constraint_tolerance;
  m.gravity = o.gravity;
  m.stops = o.stops;
  for (std::size_t i = 0; i < 3; ++i) {
    if (o.friction) {
      m.friction[i].viscous = p.drive[i].viscous;
      m.friction[i].coulomb = p.drive[i].coulomb;
    }
    // Given at the link, so the stiffness N c / omega_s does not grow with the gear ratio squared.
    m.friction[i].smoothing_speed = o.friction_smoothing_speed * p.drive[i].gear_ratio;
  }
  return m;
}

DcMotorParameters motor_parameters(const model::Parameters<double>& p, const PlantOptions& o) {
  DcMotorParameters m = dc_motor_parameters(p);
  m.current_loop_time_constant = o.current_loop_time_constant;
  return m;
}

EncoderConfig encoder_config(const model::Parameters<double>& p, const PlantOptions& o,
                             std::size_t i) {
  return EncoderConfig{p.encoder.counts_per_turn, o.encoder_index_offset[i],
                       o.encoder_index_angle[i]};
}

}  // namespace

Plant::Plant(const model::Parameters<double>& p, const PlantOptions& options)
    : params_(p),
      options_(options),
      mechanism_(p, mechanism_options(p, options)),
      motors_{DcMotor(motor_parameters(p, options)), DcMotor(motor_parameters(p, options)),
              DcMotor(motor_parameters(p, options))},
      encoders_{QuadratureEncoder(encoder_config(p, options, 0)),
                QuadratureEncoder(encoder_config(p, options, 1)),
                QuadratureEncoder(encoder_config(p, options, 2))} {
  for (const auto& d : p.drive) {
    if (!(d.gear_ratio > 0.0) || !(d.gear_efficiency > 0.0 && d.gear_efficiency <= 1.0))
      throw std::invalid_argument("plant: gear ratio must be positive and efficiency in (0, 1]");
  }
  reset(Vec3::Zero());
}

void Plant::reset(const Vec3& q, const Vec3& qdot) {
  mechanism_.set_pose(q, qdot);
  locked_ = false;
  locked_time_ = 0.0;
  brake_changed_ = {};
  for (auto& m : motors_) m.reset();
  last_motor_torque_.setZero();
  start_interval();
  update_encoders();
  const Vec3 angle = motor_angles();
  for (std::size_t i = 0; i < 3; ++i) encoders_[i].reset_index(angle(static_cast<int>(i)));
  for (auto& e : encoders_) e.latch();
}

void Plant::start_interval() {
  elapsed_ = 0.0;
  impulse_.setZero();
  brake_map_valid_ = false;  // the state changed: brake_torques evaluates the map again
  theta0_ = mechanism_.theta();
  theta_dot0_ = mechanism_.theta_dot();
  theta_ddot0_ = mechanism_.predicted_theta_ddot();
}

void Plant::advance(double dt, const Vec3& motor_torques) {
  if (!(dt > 0.0)) throw std::invalid_argument("plant: step dt must be positive");
  last_motor_torque_ = motor_torques;
  impulse_ += motor_torques * dt;
  elapsed_ += dt;
  // Close the interval when the next step would overshoot it by more than half a step.
  if (elapsed_ + 0.5 * dt >= options_.mechanics_interval) {
    mechanism_.step(elapsed_, impulse_ / elapsed_);
    start_interval();
  }
  update_encoders();
}

void Plant::close_interval() {
  if (!(elapsed_ > 0.0)) return;
  mechanism_.step(elapsed_, impulse_ / elapsed_);
  start_interval();
  update_encoders();
}

void Plant::step(double dt, const std::array<MotorCommand, 3>& commands) {
  const Vec3 omega = motor_velocities();
  Vec3 torque;
  for (std::size_t i = 0; i < 3; ++i) {
    const double mean_current = motors_[i].advance(commands[i], omega(static_cast<int>(i)), dt);
    torque(static_cast<int>(i)) = motors_[i].parameters().torque_constant * mean_current;
  }
  if (params_.brake.fitted) {
    const bool all = brake_holding(0) && brake_holding(1) && brake_holding(2);
    if (!all) locked_ = false;
    // Lock once at rest: below the speed at which a brake's slip torque would stop the shaft
    // within one exchange step anyway.
    if (all && !locked_ && omega.cwiseAbs().maxCoeff() < kLockSpeed) {
      locked_ = true;
      hold_torque_ = holding_torques();  // the pose stands still while locked
    }
    if (locked_ && !lock_holds(torque)) locked_ = false;
    if (locked_) {
      if (elapsed_ > 0.0) close_interval();
      last_motor_torque_ = torque;
      locked_time_ += dt;
      return;
    }
    torque += brake_torques(torque);
  }
  advance(dt, torque);
}

void Plant::set_brake_output(int axis, bool engaged) {
  const auto i = static_cast<std::size_t>(axis);
  if (brake_output_[i] == engaged) return;
  brake_output_[i] = engaged;
  brake_changed_[i] = time();
}

bool Plant::brake_holding(int axis) const {
  const auto i = static_cast<std::size_t>(axis);
  const auto& b = params_.brake;
  if (!b.fitted) return false;
  const double since = time() - brake_changed_[i];
  return brake_output_[i] ? since >= b.engage_time : since < b.release_time;
}

// At rest the link accelerations are affine in the motor torques (the gear is loss-free at
// standstill, friction vanishes with the speed): a(tau) = a0 + K tau, so the holding torques
// solve K tau = -a0, from the mechanism's own dynamics (once per lock).
Plant::Vec3 Plant::holding_torques() const {
  const AccelerationMap m = acceleration_map();
  return m.k.partialPivLu().solve(-m.a0);
}

Plant::AccelerationMap Plant::acceleration_map() const {
  AccelerationMap m;
  m.a0 = mechanism_.accelerations(Vec3::Zero());
  for (int j = 0; j < 3; ++j) m.k.col(j) = mechanism_.accelerations(Vec3::Unit(j)) - m.a0;
  return m;
}

// Stiction: the torques that stop every holding shaft by the end of the mechanics interval (the
// interval-start rates to zero with the accelerations affine in the torques, a(tau) = a0 + K tau,
// acceleration_map), each within the holding torque; a brake whose stopping torque would exceed
// it slips at the holding torque against the motion (kinetic friction). The sub-steps of one
// interval average to the torque that stops it, since the mechanism integrates their mean.
Plant::Vec3 Plant::brake_torques(const Vec3& motor_torques) {
  if (!brake_map_valid_) {
    brake_map_ = acceleration_map();
    brake_map_valid_ = true;
  }
  const Vec3& a0 = brake_map_.a0;
  const Eigen::Matrix3d& k = brake_map_.k;
  const double h = options_.mechanics_interval;
  const Vec3 want = -theta_dot0_ / (h > 0.0 ? h : 1e-3);
  const double limit = params_.brake.holding_torque;
  Vec3 b = Vec3::Zero();
  for (int sweep = 0; sweep < kBrakeSweeps; ++sweep) {
    for (int i = 0; i < 3; ++i) {
      if (!brake_holding(i) || !(k(i, i) > 0.0)) continue;
      const double a = a0(i) + k.row(i).dot(motor_torques + b);
      b(i) = std::clamp(b(i) + (want(i) - a) / k(i, i), -limit, limit);
    }
  }
  return b;
}

bool Plant::lock_holds(const Vec3& motor_torques) const {
  const Vec3 demand = hold_torque_ - motor_torques;
  return demand.cwiseAbs().maxCoeff() <= params_.brake.holding_torque;
}

void Plant::step_torque(double dt, const Vec3& motor_torques) {
  for (auto& m : motors_) m.reset();
  advance(dt, motor_torques);
}

Plant::Vec3 Plant::theta() const {
  return theta0_ + theta_dot0_ * elapsed_ + 0.5 * theta_ddot0_ * elapsed_ * elapsed_;
}

Plant::Vec3 Plant::theta_dot() const {
  if (locked_) return Vec3::Zero();
  return theta_dot0_ + theta_ddot0_ * elapsed_;
}

void Plant::update_encoders() {
  const Vec3 angle = motor_angles();
  for (std::size_t i = 0; i < 3; ++i) encoders_[i].update(angle(static_cast<int>(i)));
}

Plant::Vec3 Plant::motor_angles() const {
  const Vec3 th = theta();
  Vec3 a;
  for (std::size_t i = 0; i < 3; ++i)
    a(static_cast<int>(i)) = params_.drive[i].gear_ratio * th(static_cast<int>(i));
  return a;
}

Plant::Vec3 Plant::motor_velocities() const {
  const Vec3 w = theta_dot();
  Vec3 a;
  for (std::size_t i = 0; i < 3; ++i)
    a(static_cast<int>(i)) = params_.drive[i].gear_ratio * w(static_cast<int>(i));
  return a;
}

Plant::Vec3 Plant::motor_currents() const {
  return Vec3(motors_[0].current(), motors_[1].current(), motors_[2].current());
}

MotorFeedback Plant::feedback(int axis) const {
  const auto i = static_cast<std::size_t>(axis);
  MotorFeedback f;
  f.current_A = motors_[i].current();
  f.velocity_rad_s = motor_velocities()(axis);
  f.encoder_counts = encoders_[i].counts();
  f.encoder_ok = encoders_[i].ok();
  f.index_pulses = encoders_[i].index_pulses();
  f.index_counts = encoders_[i].index_counts();
  f.supply_voltage_V = params_.supply_voltage;
  return f;
}

PlantEnergy Plant::energy() const {
  const MechanismEnergy e = mechanism_.energy();
  PlantEnergy p{e.kinetic, e.potential, 0.0};
  for (const auto& m : motors_)
    p.magnetic += 0.5 * m.parameters().inductance * m.current() * m.current();
  return p;
}

}  // namespace hip::sim
