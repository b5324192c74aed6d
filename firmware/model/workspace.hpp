// firmware/model/workspace.hpp: Table 1's anatomical ranges of motion mapped onto the platform
// angles q = (alpha, beta, gamma), the limit check the supervisor uses, and the singularity
// margin of a pose. The numerical map of the singularity-free workspace is in workspace_map.hpp.
//
// Mapping (stated here once; the leg payload and gravity defaults follow it). Base frame:
// x anterior (forward), y to the left, z superior (up); gravity is -z and the leg (femur) hangs
// along -z at home, fixed to the platform (payload centre of mass at (0, 0, -l) in R(q)).
// R = Rz(alpha) Ry(beta) Rx(gamma) (eq. 4) carries the leg axis -e_z to
// -(ca sb cg + sa sg, sa sb cg - ca sg, cb cg). Table 1 gives each motion alone from the neutral
// pose, so each maps to one angle with the other two zero:
//   alpha, about z = the leg's long axis at home: internal (+) / external (-) rotation, 40 / 40.
//   beta, about y = the medio-lateral axis, motion in the sagittal x-z plane: Ry(beta) moves the
//     foot to (-sin beta, 0, -cos beta), backwards for beta > 0, so extension = +beta (45) and
//     flexion = -beta (130).
//   gamma, about x = the antero-posterior axis, motion in the coronal y-z plane: Rx(gamma) moves
//     the foot to (0, sin gamma, -cos gamma), to the left for gamma > 0. For a right hip
//     abduction (away from the midline, -y) = -gamma (60), adduction = +gamma (45).
// (A left hip mirrors gamma and alpha; the mechanism is not mirror-symmetric, so the workspace
// map states which one it evaluates: the right hip.)
#pragma once

#include <cmath>
#include <numbers>

#include "firmware/model/jacobian.hpp"
#include "firmware/model/kinematics.hpp"
#include "firmware/model/parameters.hpp"

namespace hip::model {

template <typename S>
constexpr S deg(S degrees) {
  return degrees * std::numbers::pi_v<S> / S(180);
}

// Table 1's ranges as bounds on q (rad), right hip, mapping above.
template <typename S>
struct WorkspaceLimits {
  S alpha_min = -deg(S(40));  // external rotation 40
  S alpha_max = deg(S(40));   // internal rotation 40
  S beta_min = -deg(S(130));  // flexion 130
  S beta_max = deg(S(45));    // extension 45
  S gamma_min = -deg(S(60));  // abduction 60
  S gamma_max = deg(S(45));   // adduction 45
};

template <typename S>
bool within_limits(const Vec3<S>& q, const WorkspaceLimits<S>& l = WorkspaceLimits<S>{}) {
  return q(0) >= l.alpha_min && q(0) <= l.alpha_max && q(1) >= l.beta_min && q(1) <= l.beta_max &&
         q(2) >= l.gamma_min && q(2) <= l.gamma_max;
}

// The margin the controller keeps from singularities by default: J's entries grow like
// 1 / margin, so 0.1 bounds their amplification to about ten times the home value.
template <typename S>
constexpr S kDefaultMarginThreshold = S(0.1);

// The smaller of the two singularity margins (jacobian.hpp) at pose q on the home branch;
// 0 where the inverse kinematics itself is singular or the pose is not finite.
template <typename S>
S singularity_margin(const Vec3<S>& q) {
  const IkResult<S> ik = inverse_kinematics(q);
  if (ik.status != KinStatus::kOk) return S(0);
  const Jacobians<S> j = jacobians(ik.theta, q);
  return j.a_margin < j.b_margin ? j.a_margin : j.b_margin;
}

}  // namespace hip::model
