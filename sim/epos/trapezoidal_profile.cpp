// sim/epos/trapezoidal_profile.cpp: see trapezoidal_profile.hpp.
#include "sim/epos/trapezoidal_profile.hpp"

#include <algorithm>
#include <cmath>

namespace hip::sim::epos {

void TrapezoidalProfile::ramp_to(double wanted, const Limits& l, double dt) noexcept {
  const bool speeding_up = velocity_ == 0.0 ? wanted != 0.0
                                            : (wanted > 0.0) == (velocity_ > 0.0) &&
                                                  std::abs(wanted) > std::abs(velocity_);
  if (speeding_up) {
    const double dv = l.acceleration * dt;
    velocity_ = std::clamp(wanted, velocity_ - dv, velocity_ + dv);
    return;
  }
  // Slowing down, possibly through zero: reaching zero ends this cycle's change, so a reversal
  // accelerates from the next cycle at 6083.
  const double dv = l.deceleration * dt;
  const double floor = (wanted > 0.0) == (velocity_ > 0.0) ? wanted : 0.0;
  velocity_ = velocity_ > floor ? std::max(floor, velocity_ - dv) : std::min(floor, velocity_ + dv);
}

void TrapezoidalProfile::step_to_velocity(double target, const Limits& l, double dt) noexcept {
  ramp_to(std::clamp(target, -l.velocity, l.velocity), l, dt);
  position_ += velocity_ * dt;
}

void TrapezoidalProfile::step_to_position(double target, const Limits& l, double dt) noexcept {
  const double e = target - position_;
  const double d = l.deceleration;
  if (e == 0.0 && std::abs(velocity_) <= d * dt) {
    velocity_ = 0.0;  // landed last cycle: its speed is taken away now
    return;
  }
  const double distance = std::abs(e);
  const double braking = -0.5 * d * dt + std::sqrt(0.25 * d * d * dt * dt + 2.0 * d * distance);
  const double speed = std::min({l.velocity, braking, distance / dt});
  ramp_to(std::copysign(speed, e), l, dt);
  const double after = position_ + velocity_ * dt;
  if ((target - after) * e <= 0.0 && std::abs(velocity_) <= d * dt) {
    // This cycle covers the rest at a speed the deceleration takes away in one cycle (normally
    // |v| = distance / dt; a hair more where the braking bound's rounding left a fraction of a
    // count): it ends on the target, at rest from the next cycle.
    position_ = target;
    return;
  }
  // Otherwise short of the target, or (when the target moved closer than the braking distance)
  // through it at the deceleration limit, coming back from the far side.
  position_ = after;
}

}  // namespace hip::sim::epos
