// firmware/control/pid.hpp: one motor's PID on the motor-side angle theta, gains in physical
// units, with anti-windup and the derivative acting on the measured rate.
//
//   tau = sat( tau_ff + kp (theta_d - theta) + I + kd (thetadot_d - thetadot_meas) )
//   I   += dt ( ki (theta_d - theta) + (tau_sat - tau_unsat) / T_t ),  |I| <= i_limit
//
// Derivative on measurement: the filtered measured rate (RateFilter) is compared with the
// trajectory's analytic rate thetadot_d, so the setpoint is never differentiated (no derivative
// kick when a hold pose or a move starts; for a pure regulator thetadot_d = 0 and this is the
// textbook -kd * d(theta)/dt). Anti-windup is both clamping (|I| <= integral_limit, and no
// integration pushing further into saturation) and back-calculation with tracking time constant
// T_t (0 disables back-calculation), Astrom & Hagglund, "Advanced PID Control", section 3.5.
#pragma once

#include <algorithm>
#include <cmath>

namespace hip::control {

template <typename S>
struct PidGains {
  S kp = S(0);                     // N*m/rad
  S ki = S(0);                     // N*m/(rad*s)
  S kd = S(0);                     // N*m*s/rad
  S derivative_cutoff_hz = S(60);  // Hz, first-order filter on the measured rate
  S integral_limit = S(0);         // N*m, bound on the integral term
  S tracking_time = S(0.02);       // s, back-calculation time constant T_t (0 = clamping only)
};

template <typename S>
struct PidTerms {
  S p = S(0), i = S(0), d = S(0), ff = S(0);
  S unsaturated = S(0);  // ff + p + i + d before the limit
  S output = S(0);       // after the limit
  bool saturated = false;
};

template <typename S>
class Pid {
 public:
  void reset() noexcept { integral_ = S(0); }
  S integral() const noexcept { return integral_; }

  // limit > 0 is the symmetric torque limit; enable_integral = false freezes I (not holding).
  PidTerms<S> update(const PidGains<S>& g, S theta_d, S thetadot_d, S theta, S thetadot_meas,
                     S feedforward, S limit, S dt, bool enable_integral = true) noexcept {
    PidTerms<S> t;
    const S e = theta_d - theta;
    t.ff = feedforward;
    t.p = g.kp * e;
    t.d = g.kd * (thetadot_d - thetadot_meas);
    t.i = integral_;
    t.unsaturated = t.ff + t.p + t.i + t.d;
    t.output = std::clamp(t.unsaturated, -limit, limit);
    t.saturated = t.output != t.unsaturated;
    if (enable_integral && g.ki != S(0)) {
      S di = g.ki * e;
      // Clamping: no integration that drives the output further into the limit.
      if (t.saturated && ((t.unsaturated > S(0)) == (di > S(0)))) di = S(0);
      if (g.tracking_time > S(0)) di += (t.output - t.unsaturated) / g.tracking_time;
      integral_ += dt * di;
      integral_ = std::clamp(integral_, -g.integral_limit, g.integral_limit);
    }
    return t;
  }

 private:
  S integral_ = S(0);
};

}  // namespace hip::control
