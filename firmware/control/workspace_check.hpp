// firmware/control/workspace_check.hpp: the one place the control core asks the model whether a
// pose is inside the workspace (Table 1's ranges as the model maps them onto q, workspace.hpp),
// so every caller (supervisor input, planned-motion validation, jog braking) applies the same
// rule, and a non-finite pose is never inside.
#pragma once

#include "firmware/control/trajectory_sample.hpp"
#include "firmware/model/workspace.hpp"

namespace hip::control {

template <typename S>
bool within_workspace(const model::WorkspaceLimits<S>& limits, const Vec3<S>& q) noexcept {
  return q.allFinite() && model::within_limits(q, limits);
}

}  // namespace hip::control
