// sim/epos/motion_cascade.hpp: the drive's control cascade for profile position and profile
// velocity (CiA 402-2 sections 12 and 10: PP 1, PV 3, with the trapezoidal profile generator of
// trapezoidal_profile.hpp), the cyclic synchronous modes (sections 11-13: CSP 8, CSV 9, CST 10)
// and the stop ramps of the power state machine.
//
// Structure as in the EPOS4: position loop (P, with velocity feed-forward from the interpolated
// target or the profile) -> velocity loop (PI with anti-windup) -> current loop. Position and
// velocity loops run at 2.5 kHz on an absolute 400 us grid; when the caller's step is coarser
// than 400 us, the loops run once per step over the elapsed time (an averaged model of the missed
// loop cycles; the profile generator still takes every 400 us cycle). Only the ticks that fall
// into the step run: when the caller skips time (its process stalled, epos_sim_main.cpp), the
// ticks of the gap are dropped and counted, not run as one long cycle, because a loop cycle
// hundreds of times its period integrates the velocity error that long and throws the motor.
// The 25 kHz current loop is modelled as averaged: its closed-loop bandwidth (kHz) is far above
// the mechanical dynamics at the 10 kHz / 1 kHz steps the simulator uses, so the current demand
// (after the output current limit) is passed to the motor model, which carries what the supply
// voltage, winding and back-EMF allow (see motor_seam.hpp). In CST the current demand follows the
// torque target every step (the current loop's rate is above the step rate).
#pragma once

#include <cstdint>

#include "firmware/canopen/cia402.hpp"
#include "hal/can.hpp"
#include "sim/epos/motor_seam.hpp"
#include "sim/epos/power_state_machine.hpp"
#include "sim/epos/trapezoidal_profile.hpp"

namespace hip::sim::epos {

inline constexpr hal::Nanos kMotionLoopPeriod = 400'000;  // 2.5 kHz velocity/position loops
// A stop ramp that starts in CST hands over to the velocity loop with its integrator preset to
// the current the motor carries (bumpless transfer), so a gravity-loaded axis does not sag while
// the integrator winds up from zero. unverified: the EPOS4 documentation does not say how its
// velocity controller is initialised when a quick stop interrupts CST; bumpless transfer is the
// usual practice of servo drives, and without it the hold starts with a sag of the load's
// gravity current over the integral gain.
inline constexpr bool kBumplessStopFromTorque = true;
inline constexpr hal::Nanos kCurrentLoopPeriod = 40'000;  // 25 kHz (averaged, see above)

// Controller gains. The EPOS4 keeps them in 30A0..30A3 after auto-tuning; the emulator takes them
// as configuration. Defaults are tuned for the RE 40 rotor (142 g cm^2) with a similar load
// inertia: velocity loop ~100 Hz, position loop ~8 Hz bandwidth.
struct CascadeGains {
  double velocity_kp = 0.6;   // A per rad/s
  double velocity_ki = 60.0;  // A per rad (integral of the velocity error)
  double position_kp = 50.0;  // rad/s per rad
};

// What the drive asks of the cascade for one step (SI units, motor side).
struct CascadeInputs {
  canopen::cia402::Mode mode = canopen::cia402::Mode::kNone;
  bool power = false;                  // current may flow
  StopKind stop = StopKind::kNone;     // a stop ramp overrides the mode
  double target_current_A = 0.0;       // CST: from 6071 + 60B2
  double target_velocity_rad_s = 0.0;  // CSV: from 60FF + 60B1
  double current_limit_A = 0.0;        // 3001:02
  double max_speed_rad_s = 0.0;        // 6080
  double slow_down_decel = 0.0;        // rad/s^2, 6084
  double quick_stop_decel = 0.0;       // rad/s^2, 6085
  // PP / PV, in counts at the motor: the profile runs in the position's own unit.
  double profile_target_counts = 0.0;           // PP: the active set-point
  double profile_target_velocity_counts = 0.0;  // PV: 60FF, counts/s
  TrapezoidalProfile::Limits profile_limits{};  // 6081 (<= 607F), 6083, 6084
  bool halt = false;                            // controlword bit 8: ramp to rest at 6084
};

struct CascadeOutputs {
  double current_demand_A = 0.0;
  bool current_limited = false;  // statusword bit 11 (internal limit)
  bool speed_limited = false;    // statusword bit 11
  bool stop_complete = false;    // the ramp asked for reached standstill
};

class MotionCascade {
 public:
  // Standstill: the ramp is at zero and the shaft slower than this (10 rpm).
  static constexpr double kStandstill_rad_s = 10.0 * 2.0 * 3.14159265358979323846 / 60.0;
  // The ramp also counts as complete this long after its reference reached zero, so a shaft held
  // by an external load cannot keep the state machine waiting forever.
  static constexpr hal::Nanos kStandstillTimeout = 100'000'000;

  explicit MotionCascade(CascadeGains gains = {}) : gains_(gains) {}
  void set_gains(const CascadeGains& g) noexcept { gains_ = g; }

  // Restart from the present shaft state (enable, mode change): the position reference is the
  // actual position, integrators are cleared.
  void reset(std::int64_t position_counts, hal::Nanos now) noexcept;
  // CSP: a new target position (counts, unwrapped) arrives at time `now`; the drive interpolates
  // linearly to it over `period` (60C2; 0 = take it at once).
  void set_position_target(std::int64_t target_counts, hal::Nanos now, hal::Nanos period) noexcept;

  // One step: the loops whose 400 us tick falls into [now, now + dt) run; returns the current
  // demand for [now, now + dt).
  CascadeOutputs step(hal::Nanos now, hal::Nanos dt, const CascadeInputs& in,
                      const MotorFeedback& fb, std::int64_t position_counts,
                      double counts_per_rad) noexcept;

  // Position demand (interpolated target) minus actual position, counts (60F4).
  std::int64_t following_error_counts() const noexcept { return following_error_; }
  double velocity_reference() const noexcept { return velocity_ref_; }
  // The position loop's reference (6062), counts; the actual position outside CSP and PP.
  double position_demand() const noexcept { return position_demand_; }
  const TrapezoidalProfile& profile() const noexcept { return profile_; }
  // Loop ticks that fell into gaps between steps and were not run.
  std::uint64_t dropped_ticks() const noexcept { return dropped_ticks_; }

 private:
  double position_reference(hal::Nanos now, double* feed_forward_counts_s) const noexcept;
  double velocity_loop(double reference, double measured, double dt, double limit,
                       bool& limited) noexcept;

  CascadeGains gains_;
  // interpolation segment of the CSP target
  double seg_start_ = 0.0, seg_end_ = 0.0;
  hal::Nanos seg_t0_ = 0, seg_period_ = 0;
  // loop state
  hal::Nanos next_tick_ = 0;
  bool ticks_started_ = false;
  double integral_A_ = 0.0;
  double velocity_ref_ = 0.0;
  double current_ref_ = 0.0;
  bool current_limited_ = false, speed_limited_ = false;
  std::int64_t following_error_ = 0;
  double position_demand_ = 0.0;
  std::uint64_t dropped_ticks_ = 0;
  // profile generator (PP, PV); restarted from the shaft's state at the next cycle after reset()
  TrapezoidalProfile profile_;
  bool profile_restart_ = true;
  // stop ramp state
  StopKind active_stop_ = StopKind::kNone;
  double ramp_velocity_ = 0.0;
  hal::Nanos ramp_zero_since_ = -1;
  std::int64_t hold_position_ = 0;
};

}  // namespace hip::sim::epos
