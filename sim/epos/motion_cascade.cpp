// sim/epos/motion_cascade.cpp: position -> velocity -> current cascade and stop ramps.
#include "sim/epos/motion_cascade.hpp"

#include <algorithm>
#include <cmath>

namespace hip::sim::epos {

using canopen::cia402::Mode;

void MotionCascade::reset(std::int64_t position_counts, hal::Nanos now) noexcept {
  const auto p = static_cast<double>(position_counts);
  seg_start_ = seg_end_ = p;
  seg_t0_ = now;
  seg_period_ = 0;
  integral_A_ = 0.0;
  velocity_ref_ = 0.0;
  current_ref_ = 0.0;
  following_error_ = 0;
  position_demand_ = p;
  profile_restart_ = true;
  hold_position_ = position_counts;
}

void MotionCascade::set_position_target(std::int64_t target_counts, hal::Nanos now,
                                        hal::Nanos period) noexcept {
  seg_start_ = position_reference(now, nullptr);
  seg_end_ = static_cast<double>(target_counts);
  seg_t0_ = now;
  seg_period_ = period;
}

double MotionCascade::position_reference(hal::Nanos now, double* ff) const noexcept {
  if (ff) *ff = 0.0;
  if (seg_period_ <= 0 || now >= seg_t0_ + seg_period_) return seg_end_;
  const double period_s = static_cast<double>(seg_period_) * 1e-9;
  const double frac = static_cast<double>(now - seg_t0_) / static_cast<double>(seg_period_);
  if (ff) *ff = (seg_end_ - seg_start_) / period_s;
  return seg_start_ + frac * (seg_end_ - seg_start_);
}

double MotionCascade::velocity_loop(double reference, double measured, double dt, double limit,
                                    bool& limited) noexcept {
  const double e = reference - measured;
  const double unclamped = gains_.velocity_kp * e + integral_A_;
  const double out = std::clamp(unclamped, -limit, limit);
  limited = out != unclamped;
  // Conditional integration: the integrator does not wind further into the limit.
  if (!limited || (unclamped > 0) != (e > 0)) {
    integral_A_ = std::clamp(integral_A_ + gains_.velocity_ki * e * dt, -limit, limit);
  }
  return out;
}

CascadeOutputs MotionCascade::step(hal::Nanos now, hal::Nanos dt, const CascadeInputs& in,
                                   const MotorFeedback& fb, std::int64_t position_counts,
                                   double counts_per_rad) noexcept {
  CascadeOutputs out;
  if (!ticks_started_) {
    next_tick_ = now;
    ticks_started_ = true;
  }
  if (next_tick_ < now) {  // a gap since the last step: its ticks are not run (see the header)
    const hal::Nanos behind = (now - next_tick_ + kMotionLoopPeriod - 1) / kMotionLoopPeriod;
    dropped_ticks_ += static_cast<std::uint64_t>(behind);
    next_tick_ += behind * kMotionLoopPeriod;
  }
  int ticks = 0;
  while (next_tick_ < now + std::max<hal::Nanos>(dt, 1)) {
    next_tick_ += kMotionLoopPeriod;
    ++ticks;
  }

  if (!in.power) {
    reset(position_counts, now);
    active_stop_ = StopKind::kNone;
    current_limited_ = speed_limited_ = false;
    return out;
  }

  const bool ramp = in.stop == StopKind::kSlowDownRamp || in.stop == StopKind::kQuickStopRamp ||
                    in.stop == StopKind::kCurrentLimit;
  if (in.stop != active_stop_) {
    if (ramp && active_stop_ != StopKind::kSlowDownRamp &&
        active_stop_ != StopKind::kQuickStopRamp && active_stop_ != StopKind::kCurrentLimit) {
      ramp_velocity_ = fb.velocity_rad_s;
      ramp_zero_since_ = -1;
      // From CST the velocity loop was idle: it takes over at the current the motor carries.
      if (kBumplessStopFromTorque && active_stop_ == StopKind::kNone &&
          in.mode == Mode::kCyclicSyncTorque) {
        integral_A_ = current_ref_;
      }
    }
    if (in.stop == StopKind::kNone) reset(position_counts, now);  // back to following (16)
    active_stop_ = in.stop;
  }

  const double limit = std::max(0.0, in.current_limit_A);
  if (in.stop == StopKind::kNone && in.mode == Mode::kCyclicSyncTorque) {
    current_ref_ = std::clamp(in.target_current_A, -limit, limit);
    current_limited_ = current_ref_ != in.target_current_A;
    speed_limited_ = false;
    integral_A_ = 0.0;
  } else if (ticks > 0) {
    const double loop_dt = static_cast<double>(ticks * kMotionLoopPeriod) * 1e-9;
    double ref = 0.0;
    position_demand_ = static_cast<double>(position_counts);
    if (ramp) {
      const double decel = in.stop == StopKind::kSlowDownRamp    ? in.slow_down_decel
                           : in.stop == StopKind::kQuickStopRamp ? in.quick_stop_decel
                                                                 : INFINITY;
      const double dv = decel * loop_dt;
      ramp_velocity_ =
          std::abs(ramp_velocity_) <= dv ? 0.0 : ramp_velocity_ - std::copysign(dv, ramp_velocity_);
      ref = ramp_velocity_;
    } else if (in.stop == StopKind::kHold) {
      ref = 0.0;
    } else if (in.mode == Mode::kCyclicSyncVelocity) {
      ref = in.target_velocity_rad_s;
    } else if (in.mode == Mode::kCyclicSyncPosition) {
      double ff = 0.0;
      const double pref = position_reference(now, &ff);
      position_demand_ = pref;
      following_error_ = std::llround(pref - static_cast<double>(position_counts));
      ref = (gains_.position_kp * (pref - static_cast<double>(position_counts)) + ff) /
            counts_per_rad;
    } else if (in.mode == Mode::kProfilePosition || in.mode == Mode::kProfileVelocity) {
      if (profile_restart_) {
        profile_.reset(static_cast<double>(position_counts), fb.velocity_rad_s * counts_per_rad);
        profile_restart_ = false;
      }
      const double cycle = static_cast<double>(kMotionLoopPeriod) * 1e-9;
      for (int k = 0; k < ticks; ++k) {
        if (in.halt) {
          profile_.step_to_velocity(0.0, in.profile_limits, cycle);
        } else if (in.mode == Mode::kProfilePosition) {
          profile_.step_to_position(in.profile_target_counts, in.profile_limits, cycle);
        } else {
          profile_.step_to_velocity(in.profile_target_velocity_counts, in.profile_limits, cycle);
        }
      }
      if (in.mode == Mode::kProfilePosition) {
        position_demand_ = profile_.position();
        const double e = profile_.position() - static_cast<double>(position_counts);
        following_error_ = std::llround(e);
        ref = (gains_.position_kp * e + profile_.velocity()) / counts_per_rad;
      } else {  // PV: the velocity loop follows the ramp (no position loop, as in the EPOS4)
        ref = profile_.velocity() / counts_per_rad;
      }
    } else {  // no mode (6061 holds one of the modes above): hold the position of the enable
      ref = gains_.position_kp * static_cast<double>(hold_position_ - position_counts) /
            counts_per_rad;
    }
    const double vmax = std::max(0.0, in.max_speed_rad_s);
    velocity_ref_ = std::clamp(ref, -vmax, vmax);
    speed_limited_ = velocity_ref_ != ref;
    current_ref_ =
        velocity_loop(velocity_ref_, fb.velocity_rad_s, loop_dt, limit, current_limited_);
  }

  if (ramp && ramp_velocity_ == 0.0) {
    if (ramp_zero_since_ < 0) ramp_zero_since_ = now;
    out.stop_complete = std::abs(fb.velocity_rad_s) < kStandstill_rad_s ||
                        now - ramp_zero_since_ >= kStandstillTimeout;
  }
  out.current_demand_A = current_ref_;
  out.current_limited = current_limited_;
  out.speed_limited = speed_limited_;
  return out;
}

}  // namespace hip::sim::epos
