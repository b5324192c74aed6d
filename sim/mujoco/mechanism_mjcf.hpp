// sim/mujoco/mechanism_mjcf.hpp: builds a MuJoCo (2.2) MJCF description of the 3-RRR spherical
// parallel hip joint from hip::model::Parameters<double>.
//
// The mechanism as a kinematic tree plus two loop closures (paper eq. 1-6; every body turns about
// the centre O, which is every body frame's origin):
//   proximal_i  hinge theta_i about the signed motor axis N_i (e_x, e_y, -e_z), from the world;
//   distal_i    hinge phi_i about P_i, from proximal_i;
//   platform    hinge psi about S_1, from distal_1 (chain 1 is the tree's spine);
//   payload     welded to the platform (only when its mass is > 0);
//   chains 2, 3 closed onto the platform by a <connect> equality at the point r S_i: with both
//               bodies pinned at O, making that point common leaves exactly a hinge about S_i.
// Body frames are the ones the parameters are given in (firmware/model/body_frames.hpp):
// proximal_i = [N_i, P_i, N_i x P_i] with eq. 2's N_i (N_3 = +e_z, so hinge theta_3 is that body's
// -x axis), distal_i = [P_i, S_i, P_i x S_i], platform and payload = R(q); at qpos = 0 the
// mechanism is at home (theta = 0, q = 0), so the joint angles theta_i are the model's theta_i
// exactly.
// Each body gets its mass, centre of mass and full inertia tensor in that frame (fullinertia, or
// quat + diaginertia diagonalized here: MjcfOptions::inertia).
//
// Inverse dynamics (closed_loop_inverse_dynamics.hpp) disables the constraints and uses the open
// tree; a forward-simulation plant uses the same text with the constraint softness it needs.
// Written by hand: MJCF is the only model input MuJoCo 2.2 has (mjSpec came in 3.2).
#pragma once

#include <array>
#include <string>

#include "firmware/model/parameters.hpp"

namespace hip::sim {

// How an inertia tensor reaches MuJoCo. kFullInertia writes the tensor itself (fullinertia) and
// lets MuJoCo's compiler diagonalize it; its eigen-solver stops at ~1e-8 relative error in the
// reconstructed tensor, which limits torque agreement to ~1e-11. kPrincipalAxes diagonalizes
// here (Eigen's self-adjoint solver, round-off only) and writes quat + diaginertia: the same
// tensor, to ~1e-16.
enum class InertiaForm { kFullInertia, kPrincipalAxes };

struct MjcfOptions {
  double timestep = 1e-3;      // s, for a forward-simulation plant
  double anchor_radius = 0.1;  // m, distance of the loop-closure point from O along S_i
  // Softness of the loop closures (MuJoCo's solref = (timeconst, dampratio), solimp), used only
  // when the constraints are enabled (forward simulation).
  std::array<double, 2> solref{0.02, 1.0};
  std::array<double, 5> solimp{0.9, 0.95, 0.001, 0.5, 2.0};
  // Add each motor's rotor inertia reflected to the link (rotor_inertia * gear_ratio^2) as the
  // armature of hinge theta_i. Off by default: the rigid-body link torques exclude it.
  bool rotor_armature = false;
  InertiaForm inertia = InertiaForm::kFullInertia;
  bool visual_geoms = true;  // massless, collision-free capsules to look at the model
};

// Names of the generated elements; chain index i = 0, 1, 2 is the paper's chain i + 1.
std::string proximal_body_name(int i);  // "proximal1".."proximal3"
std::string distal_body_name(int i);    // "distal1".."distal3"
std::string theta_joint_name(int i);    // "theta1".. (hinge of proximal_i)
std::string phi_joint_name(int i);      // "phi1".. (hinge of distal_i)
std::string distal_site_name(int i);    // "distal1_s".. the point anchor_radius * S_i on distal_i
std::string platform_site_name(int i);  // "platform_s1".. the same point on the platform
inline constexpr const char* kPlatformBody = "platform";
inline constexpr const char* kPayloadBody = "payload";
inline constexpr const char* kPsiJoint = "psi";  // hinge of the platform about S_1

// The MJCF text. Throws std::invalid_argument naming the body whose mass properties MuJoCo would
// reject (negative mass, non-finite values).
std::string mechanism_mjcf(const model::Parameters<double>& params,
                           const MjcfOptions& options = {});

}  // namespace hip::sim
