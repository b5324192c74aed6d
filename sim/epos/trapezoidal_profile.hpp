// sim/epos/trapezoidal_profile.hpp: the drive's trajectory generator for profile position and
// profile velocity (CiA 402-2 section 8.2.1 / 10.2; 6086 = 0, linear ramps): a position and
// velocity demand advanced once per position-loop cycle, speeding up at the profile acceleration
// (6083), slowing down at the profile deceleration (6084), never faster than the profile velocity
// (6081, bounded by 607F). It works online from any state (moving, moving away from the target,
// a target changed mid-move), so a new set-point, a halt and its release, or a mode switch while
// moving are all the same call.
//
// Time is discrete: with p' = p + v' dt, a demand at v' can still stop within the remaining
// distance e when v'^2 / (2 d) + v' dt / 2 <= e (the sum of the braking steps); the largest such v'
// is the braking bound. The last cycle lands exactly on the target at a speed below d dt, which
// the next cycle takes away.
#pragma once

namespace hip::sim::epos {

class TrapezoidalProfile {
 public:
  // Counts and counts per second at the motor shaft.
  struct Limits {
    double velocity = 0.0;      // > 0
    double acceleration = 0.0;  // > 0, when |v| grows
    double deceleration = 0.0;  // > 0, when |v| shrinks
  };

  // Restart from the shaft's present state.
  void reset(double position, double velocity) noexcept {
    position_ = position;
    velocity_ = velocity;
  }
  // One cycle towards `target` (arriving at rest).
  void step_to_position(double target, const Limits& l, double dt) noexcept;
  // One cycle towards the velocity `target` (PV; 0 for a halt).
  void step_to_velocity(double target, const Limits& l, double dt) noexcept;

  double position() const noexcept { return position_; }
  double velocity() const noexcept { return velocity_; }
  bool at_rest_on(double target) const noexcept { return position_ == target && velocity_ == 0.0; }

 private:
  // Moves velocity_ towards `wanted` by at most a dt (growing |v|) or d dt (shrinking |v|).
  void ramp_to(double wanted, const Limits& l, double dt) noexcept;

  double position_ = 0.0;
  double velocity_ = 0.0;
};

}  // namespace hip::sim::epos
