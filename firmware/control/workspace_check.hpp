// firmware/control/workspace_check.hpp: the one place the control core asks the model whether a
// pose is inside the workspace (Table 1's ranges as the model maps them onto q, workspace.hpp),
// so every caller (supervisor input, planned-motion validation, jog braking) applies the same
// rule, and a non-finite pose is never inside; recovery's exit asks the same with a margin.
#pragma once

#include "firmware/control/trajectory_sample.hpp"
#include "firmware/model/workspace.hpp"

namespace hip::control {

template <typename S>
bool within_workspace(const model::WorkspaceLimits<S>& limits, const Vec3<S>& q) noexcept {
  return q.allFinite() && model::within_limits(q, limits);
}

// Inside the limits by at least `margin` (rad) on every side (recovery.hpp's exit hysteresis).
template <typename S>
bool within_workspace_by(const model::WorkspaceLimits<S>& limits, const Vec3<S>& q,
                         S margin) noexcept {
  model::WorkspaceLimits<S> l = limits;
  l.alpha_min += margin;
  l.alpha_max -= margin;
  l.beta_min += margin;
  l.beta_max -= margin;
  l.gamma_min += margin;
  l.gamma_max -= margin;
  return within_workspace(l, q);
}

}  // namespace hip::control
