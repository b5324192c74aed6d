// firmware/model/kinematics.hpp: position kinematics of the 3-RRR orthogonal spherical parallel
// mechanism, paper eq. 1-6: the joint axes, the constraint f(theta, q) = 0, closed-form inverse
// kinematics theta(q) and Newton forward kinematics q(theta).
//
// Axes (all through the centre O, base frame, unit vectors; chain index i = 0, 1, 2 in code is
// chain i + 1 of the paper):
//   motor axes     N_1 = e_x, N_2 = e_y, N_3 = -e_z, signed: eq. 2's axis lines (e_x, e_y, e_z)
//                  with the sense eq. 1 turns theta_i in (theta_3 turns P_3 about -e_z). In the
//                  kinematics, the Jacobians and the motion of the bodies N_i is this signed
//                  axis; the body frames use eq. 2's unsigned one (body_frames.hpp).
//   intermediate   P_1 = (0, -s1, c1), P_2 = (c2, 0, -s2), P_3 = (-s3, -c3, 0), eq. 1 as printed,
//                  i.e. P_i = Rot(N_i, theta_i) p_i with p_1 = e_z, p_2 = e_x, p_3 = -e_y.
//   platform       S_i = R(q) s_i, s_1 = e_y, s_2 = e_z, s_3 = -e_x (eq. 5).
//   constraint     f_i = P_i . S_i = 0 (eq. 6: the distal link keeps P_i perpendicular to S_i).
// Inverse kinematics: f_i = 0 says P_i is perpendicular to both N_i and S_i, so P_i =
// +-(N_i x S_i)/|N_i x S_i|; the branch continuous with theta = 0 at q = 0 is
//   theta_1 = atan2(S1z, S1y), theta_2 = atan2(S2x, S2z), theta_3 = atan2(S3y, -S3x),
// and with S_3 = (-ca cb, -sa cb, sb) the last one is theta_3 = -alpha exactly (for cos beta > 0),
// which is how home_branch_theta computes it.
// The inverse kinematics is singular (a type-1 singularity, A_ii = 0) where S_i is parallel to
// N_i: theta_i is then undetermined.
// Forward kinematics has up to eight assembly modes; Newton from a guess (normally the previous
// cycle's pose) stays on the one the guess is in, and the result is checked against the inverse
// kinematics so that a pose on another branch is reported, not returned silently.
// Written by hand: the closed forms are specific to this mechanism; no library has them.
#pragma once

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string_view>
#include <type_traits>

#include "firmware/model/body_frames.hpp"
#include "firmware/model/parameters.hpp"
#include "firmware/model/rotation.hpp"
#include "firmware/model/trig.hpp"

namespace hip::model {

enum class KinStatus : std::uint8_t { kOk, kSingular, kOutOfReach, kNoConvergence };

constexpr std::string_view kin_status_name(KinStatus s) {
  switch (s) {
    case KinStatus::kOk:
      return "ok";
    case KinStatus::kSingular:
      return "singular";
    case KinStatus::kOutOfReach:
      return "out_of_reach";
    case KinStatus::kNoConvergence:
      return "no_convergence";
  }
  return "unknown";
}

// Threshold below which a sine of an axis angle, or |det B|, counts as singular: 1000 machine
// epsilons (2.2e-13 in double, 1.2e-4 in float), i.e. where the scalar type can no longer
// resolve the direction.
template <typename S>
constexpr S singular_threshold() {
  return S(1000) * std::numeric_limits<S>::epsilon();
}

// Signed motor axis N_i (i = 0, 1, 2): e_x, e_y, -e_z, the axis theta_i turns about.
template <typename S>
Vec3<S> motor_axis(int i) {
  return motor_turn_sign<S>(i) * frame_axis<S>(i);
}

// The three motor axes as columns: diag(1, 1, -1), written out (every Newton step of the forward
// kinematics builds it; tests/model checks it against motor_axis).
template <typename S>
Mat3<S> motor_axes() {
  Mat3<S> n;
  n = rows3<S>(S(1), S(0), S(0),  //
               S(0), S(1), S(0),  //
               S(0), S(0), S(-1));
  return n;
}

// Columns P_1, P_2, P_3 of eq. 1.
// In float (the MCU's per-cycle forward kinematics) by sin_cos (trig.hpp); in double by <cmath>,
// whose bits the host's baselines hold.
template <typename S>
Mat3<S> intermediate_axes(const Vec3<S>& theta) {
  using std::cos;
  using std::sin;
  S c1, s1, c2, s2, c3, s3;
  if constexpr (std::is_same_v<S, float>) {
    const SinCos<S> a = sin_cos(theta(0)), b = sin_cos(theta(1)), c = sin_cos(theta(2));
    c1 = a.c, s1 = a.s, c2 = b.c, s2 = b.s, c3 = c.c, s3 = c.s;
  } else {
    c1 = cos(theta(0)), s1 = sin(theta(0));
    c2 = cos(theta(1)), s2 = sin(theta(1));
    c3 = cos(theta(2)), s3 = sin(theta(2));
  }
  Mat3<S> p;
  p = rows3<S>(S(0), c2, -s3,   //
               -s1, S(0), -c3,  //
               c1, -s2, S(0));
  return p;
}

// The platform axes in the platform frame: columns s_1 = e_y, s_2 = e_z, s_3 = -e_x (eq. 5).
template <typename S>
Mat3<S> platform_axes_local() {
  Mat3<S> s;
  s = rows3<S>(S(0), S(0), S(-1),  //
               S(1), S(0), S(0),   //
               S(0), S(1), S(0));
  return s;
}

// Columns S_i = R s_i in the base frame (eq. 5): R e_y, R e_z, -R e_x, picked from R's columns
// (the same numbers as R * platform_axes_local(), without the 27 multiplications).
template <typename S>
Mat3<S> platform_axes_from_rotation(const Mat3<S>& r) {
  Mat3<S> s;
  s.col(0) = r.col(1);
  s.col(1) = r.col(2);
  s.col(2) = -r.col(0);
  return s;
}

template <typename S>
Mat3<S> platform_axes(const Vec3<S>& q) {
  return platform_axes_from_rotation(rotation(q));
}

// f_i = P_i . S_i (eq. 6) from the axes as columns.
template <typename S>
Vec3<S> constraint_from_axes(const Mat3<S>& p, const Mat3<S>& s) {
  return (p.cwiseProduct(s)).colwise().sum().transpose();
}

// f_i(theta, q) = P_i . S_i (eq. 6).
template <typename S>
Vec3<S> constraint(const Vec3<S>& theta, const Vec3<S>& q) {
  return constraint_from_axes(intermediate_axes(theta), platform_axes(q));
}

template <typename S>
struct IkResult {
  KinStatus status = KinStatus::kOk;
  Vec3<S> theta = Vec3<S>::Zero();
};

// x - x is 0 for a finite x and NaN for an infinite or NaN one, and NaN propagates through the
// sum: one comparison instead of three classifications (this is on every cycle's path).
template <typename S>
bool all_finite(const Vec3<S>& v) {
  const S z = (v(0) - v(0)) + (v(1) - v(1)) + (v(2) - v(2));
  return z == z;
}

// theta on the home branch from R(q): theta_1, theta_2 by atan2 of S_i's components in the
// plane normal to N_i, and theta_3 = -alpha exactly: S_3 = -R e_x = (-ca cb, -sa cb, sb) gives
// atan2(-sa cb, ca cb), which is -alpha wherever cos(beta) > 0 and alpha lies in [-pi, pi]
// (atan2's range); only outside that (never in the workspace) is atan2 called for it. One
// function for inverse_kinematics and the fused inverse_dynamics, so both give the same bits.
// atan2_fast (trig.hpp) is <cmath>'s atan2 to about an ulp, at a fraction of its cost.
template <typename S>
Vec3<S> home_branch_theta(const Mat3<S>& r, S alpha, S cos_beta) {
  using std::abs;
  // S_1 = R e_y: (c, s) = (S1y, S1z); S_2 = R e_z: (S2z, S2x); S_3 = -R e_x: (-S3x, S3y).
  const S theta3 = (cos_beta > S(0) && abs(alpha) <= std::numbers::pi_v<S>)
                       ? -alpha
                       : atan2_fast(-r(1, 0), r(0, 0));
  return Vec3<S>(atan2_fast(r(2, 1), r(1, 1)), atan2_fast(r(0, 2), r(2, 2)), theta3);
}

// |(x, y)|. In float (components of unit vectors, no overflow to guard against) a square root,
// the FPU's one instruction; in double std::hypot, whose bits the host's baselines hold.
template <typename S>
S norm2(S x, S y) {
  if constexpr (std::is_same_v<S, float>) {
    return std::sqrt(x * x + y * y);
  } else {
    return std::hypot(x, y);
  }
}

// The inverse kinematics from R(q) and its columns S_i, already evaluated (the forward
// kinematics has them from its last Newton evaluation).
// The inverse kinematics' singularity test on the columns S_i: some S_i's components in the plane
// perpendicular to N_i, the (cos, sin) of theta_i up to their length, too short to give theta_i.
template <typename S>
bool ik_singular(const Mat3<S>& s) {
  const S c1 = s(1, 0), s1 = s(2, 0);
  const S c2 = s(2, 1), s2 = s(0, 1);
  const S c3 = -s(0, 2), s3 = s(1, 2);
  const S t = singular_threshold<S>();
  return norm2(c1, s1) < t || norm2(c2, s2) < t || norm2(c3, s3) < t;
}

template <typename S>
IkResult<S> inverse_kinematics_from(const Mat3<S>& rot, const Mat3<S>& s, S alpha, S cos_beta) {
  IkResult<S> r;
  r.theta = home_branch_theta(rot, alpha, cos_beta);
  if (ik_singular(s)) r.status = KinStatus::kSingular;
  return r;
}

// Closed-form inverse kinematics on the home branch. kOutOfReach for a non-finite pose,
// kSingular where some S_i is (numerically) parallel to its motor axis; theta is then the
// value atan2 gives, but it is not determined by q.
template <typename S>
IkResult<S> inverse_kinematics(const Vec3<S>& q) {
  IkResult<S> r;
  if (!all_finite(q)) {
    r.status = KinStatus::kOutOfReach;
    return r;
  }
  const EulerTrig<S> trig = euler_trig(q);
  const Mat3<S> rot = rotation(trig);
  return inverse_kinematics_from(rot, platform_axes_from_rotation(rot), q(0), trig.cb);
}

// A = df/dtheta (diagonal: f_i depends on theta_i only) and the matrix M whose rows are
// (S_i x P_i)^T, with B = df/dq = M E(q). Shared by the Jacobian and the forward kinematics.
template <typename S>
struct ConstraintGradients {
  Mat3<S> n, p, s;    // axes as columns
  Mat3<S> r;          // R(q)
  Vec3<S> a_diag;     // A_ii = (N_i x P_i) . S_i
  Mat3<S> m;          // rows (S_i x P_i)^T: df/d(rotation vector of the platform)
  Mat3<S> e;          // E(q)
  Mat3<S> b;          // M E
  EulerTrig<S> trig;  // sines and cosines of q, for Edot without calling sin/cos again
};

// From the intermediate axes (columns P_i, already evaluated at theta) and the sines and cosines
// of q (evaluated once per cycle; kept in g for Edot).
// A's diagonal and M's rows from the axes P_i and S_i (columns); the forward kinematics takes
// only these where it needs no B.
template <typename S>
void constraint_rows(const Mat3<S>& p, const Mat3<S>& s, Vec3<S>& a_diag, Mat3<S>& m) {
  const Mat3<S> n = motor_axes<S>();
  for (int i = 0; i < 3; ++i) {
    const Vec3<S> ni = n.col(i), pi = p.col(i), si = s.col(i);
    // dP_i/dtheta_i = N_i x P_i (P_i turns about N_i).
    a_diag(i) = ni.cross(pi).dot(si);
    // dS_i/dq_j = E_j x S_i, so df_i/dq_j = P_i . (E_j x S_i) = E_j . (S_i x P_i).
    m.row(i) = si.cross(pi).transpose();
  }
}

template <typename S>
ConstraintGradients<S> constraint_gradients_from_trig(const Mat3<S>& p, const EulerTrig<S>& trig) {
  ConstraintGradients<S> g;
  g.n = motor_axes<S>();
  g.p = p;
  g.trig = trig;
  g.r = rotation(g.trig);
  g.s = platform_axes_from_rotation(g.r);
  constraint_rows(g.p, g.s, g.a_diag, g.m);
  g.e = angular_velocity_matrix(g.trig);
  g.b = g.m * g.e;
  return g;
}

// From the intermediate axes and q: lets Newton's method keep P fixed while it iterates on q.
template <typename S>
ConstraintGradients<S> constraint_gradients_from_axes(const Mat3<S>& p, const Vec3<S>& q) {
  return constraint_gradients_from_trig(p, euler_trig(q));
}

template <typename S>
ConstraintGradients<S> constraint_gradients(const Vec3<S>& theta, const Vec3<S>& q) {
  return constraint_gradients_from_axes(intermediate_axes(theta), q);
}

template <typename S>
struct FkResult {
  KinStatus status = KinStatus::kOk;
  Vec3<S> q = Vec3<S>::Zero();
  int iterations = 0;
  // The singularity margins at (theta, q) (jacobian.hpp: min |A_ii| and |det M|), from the
  // gradients the branch check evaluates anyway; set when the branch check ran (status kOk or
  // kSingular after convergence), else 0.
  S a_margin = S(0), b_margin = S(0);
};

// The sines and cosines of a pose with the pose they belong to (bit for bit): the controller seeds
// each cycle's forward kinematics with the previous cycle's root, whose sines and cosines that
// forward kinematics evaluated last, so the first Newton evaluation takes them from here instead
// of three sin_cos calls.
template <typename S>
struct PoseTrig {
  Vec3<S> q = Vec3<S>::Zero();
  EulerTrig<S> trig{};
  bool valid = false;

  // valid for exactly q (bitwise: -0 and +0 have sines of opposite sign).
  bool holds(const Vec3<S>& p) const noexcept {
    using U = std::conditional_t<sizeof(S) == 4, std::uint32_t, std::uint64_t>;
    static_assert(sizeof(U) == sizeof(S));
    return valid && std::bit_cast<U>(q(0)) == std::bit_cast<U>(p(0)) &&
           std::bit_cast<U>(q(1)) == std::bit_cast<U>(p(1)) &&
           std::bit_cast<U>(q(2)) == std::bit_cast<U>(p(2));
  }
};

// Newton's method on f(theta, q) = 0 for q, starting at q_guess, at most max_iterations steps.
// kOutOfReach: non-finite input, or the root found lies on another inverse-kinematics branch
// (some chain would need P_i reversed, theta_i + pi: not the home assembly);
// kSingular: B = df/dq became singular on the way; kNoConvergence: the step did not shrink
// below tolerance within max_iterations. q holds the last iterate in every case.
// With `seed`: its sines and cosines serve the first evaluation when they are q_guess's, and on a
// converged return it holds those of the last evaluation's pose (r.q unless a last step below
// step_tol left it, see below); otherwise it is marked invalid. The result is the same bit for
// bit with or without it.
template <typename S>
FkResult<S> forward_kinematics(const Vec3<S>& theta, const Vec3<S>& q_guess, int max_iterations,
                               PoseTrig<S>* seed) {
  using std::abs;
  FkResult<S> r;
  r.q = q_guess;
  const bool seeded = seed != nullptr && seed->holds(q_guess);
  if (seed != nullptr) seed->valid = false;
  if (!all_finite(theta) || !all_finite(q_guess)) {
    r.status = KinStatus::kOutOfReach;
    return r;
  }
  const S step_tol = S(64) * std::numeric_limits<S>::epsilon();
  const S f_tol = S(4) * std::numeric_limits<S>::epsilon();
  bool converged = false;
  bool at_q = true;  // the last evaluation was at r.q (false after a step)
  const Mat3<S> p_axes = intermediate_axes(theta);
  // The pose part of each evaluation (R and S at q_g); A, M and B only where they are used: B for
  // a step, A and M once at the end.
  EulerTrig<S> trig;
  Mat3<S> s_axes;
  Vec3<S> q_g = r.q;  // where trig and s_axes were evaluated
  const auto evaluate = [&](const EulerTrig<S>& t) {
    trig = t;
    s_axes = platform_axes_from_rotation(rotation(trig));
    q_g = r.q;
    at_q = true;
  };
  Vec3<S> a_diag;
  Mat3<S> m;
  while (true) {
    evaluate(seeded && r.iterations == 0 ? seed->trig : euler_trig(r.q));
    const Vec3<S> f = constraint_from_axes(p_axes, s_axes);
    if (f.cwiseAbs().maxCoeff() <= f_tol) {
      converged = true;
      break;
    }
    if (r.iterations >= max_iterations) break;
    constraint_rows(p_axes, s_axes, a_diag, m);
    const Mat3<S> b = m * angular_velocity_matrix(trig);
    const S det_b = b.determinant();
    if (!(abs(det_b) >= singular_threshold<S>())) {
      r.status = KinStatus::kSingular;
      return r;
    }
    const Vec3<S> step = b.inverse() * f;
    r.q -= step;
    at_q = false;
    ++r.iterations;
    if (step.cwiseAbs().maxCoeff() <= step_tol) {
      converged = true;
      break;
    }
  }
  if (!converged) {
    r.status = KinStatus::kNoConvergence;
    return r;
  }
  // One evaluation at the root serves the branch check and the margins (the same numbers as
  // inverse_kinematics(r.q) and jacobians(theta, r.q) would compute again). In float (the MCU's
  // cycle) a last step below step_tol leaves the evaluation before it: margins and branch that
  // far from the root differ in the last bits only, and an evaluation is a quarter of the pose
  // estimate's cost. In double the evaluation at the root, the bits the host's baselines hold.
  if (!at_q && !std::is_same_v<S, float>) evaluate(euler_trig(r.q));
  if (seed != nullptr) *seed = {q_g, trig, true};
  constraint_rows(p_axes, s_axes, a_diag, m);
  r.a_margin = a_diag.cwiseAbs().minCoeff();
  r.b_margin = abs(m.determinant());
  // The same root must come out of the inverse kinematics, or it belongs to another branch, whose
  // theta_i differs by pi; half of that separates the two robustly: |wrap(theta_i(IK) - theta_i)|
  // <= pi/2. Without the atan2: theta_i(IK) is the direction of S_i's components (c_i, s_i) in
  // the plane normal to N_i, theta_i's (cos, sin) are in P_i, and A_ii = (N_i x P_i) . S_i works
  // out to -sigma_i (cos theta_i c_i + sin theta_i s_i) with sigma = (+1, +1, -1) (eq. 1's signs;
  // inverse_dynamics.hpp: A = diag(-h_1, -h_2, h_3) on the home branch). So the angle is within
  // pi/2 exactly when -sigma_i A_ii >= 0.
  if (-a_diag(0) < S(0) || -a_diag(1) < S(0) || a_diag(2) < S(0)) {
    r.status = KinStatus::kOutOfReach;
    return r;
  }
  if (ik_singular(s_axes)) r.status = KinStatus::kSingular;
  return r;
}

template <typename S>
FkResult<S> forward_kinematics(const Vec3<S>& theta, const Vec3<S>& q_guess,
                               int max_iterations = 20) {
  return forward_kinematics<S>(theta, q_guess, max_iterations, nullptr);
}

}  // namespace hip::model
