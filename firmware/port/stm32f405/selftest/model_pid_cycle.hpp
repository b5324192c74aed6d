// firmware/port/stm32f405/selftest/model_pid_cycle.hpp: a stand-in control cycle built from the
// controller's math alone, docs/DESIGN.md section 2 step 4, without the CAN edge or the mode
// machine:
// reference q_d(t) (a smooth three-axis motion from rest), inverse kinematics theta_d (paper
// eq. 1-6), rates and accelerations from the constraint Jacobians (eq. 7-8), singularity margins
// from J, computed-torque feedforward from the inverse dynamics (eq. 34-35, done as tau = J^T F,
// see dynamics.hpp) on the motor side, and per motor the control library's PID on theta with the
// measured rate from its RateFilter. Kept as the fallback cycle under test (and a cost baseline)
// next to the full hip::control::Controller (controller_cycle.hpp).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "firmware/control/pid.hpp"
#include "firmware/control/rate_filter.hpp"
#include "firmware/model/default_parameters.hpp"
#include "firmware/model/dynamics.hpp"
#include "firmware/model/jacobian.hpp"
#include "firmware/model/kinematics.hpp"
#include "firmware/port/stm32f405/selftest/cycle_io.hpp"

namespace hip::port::selftest {

// Reference motion: each q axis goes a_i (1 - cos(w_i t)) / 2, i.e. starts at rest at home and
// swings smoothly to a_i and back; amplitudes well inside the workspace (|beta| < 0.3 rad).
template <typename S>
struct Reference {
  Vec3<S> q, qdot, qddot;
};

template <typename S>
Reference<S> reference(S t) {
  using std::cos;
  using std::sin;
  const Vec3<S> a(S(0.30), S(-0.25), S(0.20));  // rad
  const Vec3<S> w(S(2) * std::numbers::pi_v<S> * S(0.8), S(2) * std::numbers::pi_v<S> * S(0.6),
                  S(2) * std::numbers::pi_v<S> * S(1.0));  // rad/s
  Reference<S> r;
  for (int i = 0; i < 3; ++i) {
    r.q(i) = a(i) * (S(1) - cos(w(i) * t)) / S(2);
    r.qdot(i) = a(i) * w(i) * sin(w(i) * t) / S(2);
    r.qddot(i) = a(i) * w(i) * w(i) * cos(w(i) * t) / S(2);
  }
  return r;
}

template <typename S>
class ModelPidCycle {
 public:
  ModelPidCycle() : p_(model::default_parameters<S>()) {
    // Per motor: bandwidth 25 Hz, damping 1, on the home-pose inertia (rotor + links), which the
    // feedforward leaves to the feedback only the model error and the start-up transient.
    const S inertia = S(2.5e-3);  // kg m^2, about the home-pose diagonal of the mass matrix
    const S w = S(2) * std::numbers::pi_v<S> * S(25);
    gains_.kp = inertia * w * w;
    gains_.kd = S(2) * inertia * w;
    gains_.ki = gains_.kp * S(2);
    gains_.integral_limit = S(0.05);
    gains_.derivative_cutoff_hz = S(80);
    limit_ = p_.current_limit * p_.motor.torque_constant;
  }

  void reset(const Vec3<S>& theta0) {
    for (int i = 0; i < 3; ++i) {
      pid_[static_cast<std::size_t>(i)].reset();
      rate_[static_cast<std::size_t>(i)].reset(theta0(i));
    }
  }

  CycleOutput<S> step(const CycleInput<S>& in) {
    CycleOutput<S> out;
    const S dt = S(kCyclePeriodS);
    const Reference<S> ref = reference(S(in.step) * dt);
    const model::IkResult<S> ik = model::inverse_kinematics(ref.q);
    if (ik.status != model::KinStatus::kOk) {
      out.status = CycleStatus::kIkFailed;
      return out;  // zero torque: the supervisor's safe output
    }
    const model::Jacobians<S> jac = model::jacobians(ik.theta, ref.q);
    if (jac.a_margin < S(0.05) || jac.b_margin < S(0.05)) out.status = CycleStatus::kNearSingular;
    const Vec3<S> thetadot_d = model::theta_rate(ik.theta, ref.q, ref.qdot);
    const Vec3<S> thetaddot_d = model::theta_accel(ik.theta, ref.q, ref.qdot, ref.qddot);
    const Vec3<S> tau_ff = model::motor_torques(p_, ik.theta, ref.q, thetadot_d, thetaddot_d);
    for (int i = 0; i < 3; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const S rate = rate_[k].update(in.theta(i), true, dt, gains_.derivative_cutoff_hz);
      out.tau(i) = pid_[k].update(gains_, ik.theta(i), thetadot_d(i), in.theta(i), rate, tau_ff(i),
                                  limit_, dt).output;
    }
    out.theta_d = ik.theta;
    return out;
  }

 private:
  model::Parameters<S> p_;
  control::PidGains<S> gains_{};
  S limit_ = S(0);
  std::array<control::Pid<S>, 3> pid_{};
  std::array<control::RateFilter<S>, 3> rate_{};
};

}  // namespace hip::port::selftest
