// sim/identify/regressor.hpp: the dynamics model written as Y(theta, thetadot, thetaddot) phi,
// linear in the mechanism's mass parameters and each motor's rotor inertia and friction.
//
// Why it is linear: dynamics_model.hpp's torque is a sum of body moments
//   moment_b = I_b w' + w x I_b w - (m c)_b x g',
// each linear in the body's inertia about O (I_b) and first mass moment (m c)_b, projected by
// kinematic factors only (virtual work, tau = sum W_b^T moment_b); the motor side
// (motor_torques_for_drives) adds J_r n thetaddot + b n thetadot + c sign(thetadot) and divides
// the link torque by the gear (n eta, or n / eta when braking). The columns of Y are therefore the
// model's own torque for a parameter set that holds a single 1 (link_torques_on_loop evaluated
// once per mass parameter on the same kinematics): exact, not finite differences, and
// tests/identify checks Y phi(p) against inverse_dynamics(p) for random p.
//
// phi (kParameterCount = 57), SI units:
//   proximal i (4 each): Ixx about O along N_i, (m c) in the spin frame [N_i, P_i, N_i x P_i]
//   distal i (9 each):   I about O (xx, xy, xz, yy, yz, zz), (m c), body frame
//   platform (9):        platform plus payload, the same, frame R(q)
//   drive i (3 each):    rotor inertia (kg m^2), viscous (N m s/rad), Coulomb (N m), motor side
// The body mass itself never enters (every body turns about O), so it is not a parameter.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>

#include "firmware/model/parameters.hpp"

namespace hip::identify {

inline constexpr int kProximalParams = 4;
inline constexpr int kBodyParams = 9;
inline constexpr int kDriveParams = 3;
inline constexpr int kProximalOffset = 0;
inline constexpr int kDistalOffset = kProximalOffset + 3 * kProximalParams;  // 12
inline constexpr int kPlatformOffset = kDistalOffset + 3 * kBodyParams;      // 39
inline constexpr int kDriveOffset = kPlatformOffset + kBodyParams;           // 48
inline constexpr int kParameterCount = kDriveOffset + 3 * kDriveParams;      // 57

using Vec3d = Eigen::Vector3d;
using ParamVector = Eigen::Matrix<double, kParameterCount, 1>;
using RegressorRows = Eigen::Matrix<double, 3, kParameterCount>;

// The motor state of one sample: link-side angles, rates, accelerations (rad, rad/s, rad/s^2) and
// the pose q the angles close the loop at (forward kinematics).
struct MotorState {
  Vec3d theta = Vec3d::Zero(), thetadot = Vec3d::Zero(), thetaddot = Vec3d::Zero();
  Vec3d q = Vec3d::Zero();
};

// What the regressor takes as known: gravity, and per drive its gear ratio and efficiency.
struct KnownConstants {
  Vec3d gravity = Vec3d(0, 0, -9.81);
  std::array<double, 3> gear_ratio{1, 1, 1};
  std::array<double, 3> gear_efficiency{1, 1, 1};
};
KnownConstants known_constants(const model::Parameters<double>& p);

// phi of a parameter set (the payload folded into the platform).
ParamVector parameter_vector(const model::Parameters<double>& p);

// Y at one sample: motor-shaft torques (N m) = Y phi. motoring[i] picks the gear's direction
// (load / (n eta) when the link torque drives the motion, load eta / n when it brakes; irrelevant
// at eta = 1).
RegressorRows regressor(const MotorState& x, const KnownConstants& k,
                        const std::array<bool, 3>& motoring);

// The link-side torque dual to theta of each mass parameter (the first kDriveOffset columns of
// Y before the gear): what regressor() scales.
Eigen::Matrix<double, 3, kDriveOffset> link_regressor(const MotorState& x, const Vec3d& gravity);

// The pose the angles close the loop at (Newton from q_guess); false when it does not converge.
bool pose_of(const Vec3d& theta, const Vec3d& q_guess, Vec3d& q);

// A readable name of parameter j ("distal_2.Iyz", "drive_1.coulomb", ...).
std::string parameter_name(int j);

// A typical magnitude of each parameter for a parameter set (for column scaling): the largest
// entry of its group in p, or a floor where p has none.
ParamVector parameter_scale(const model::Parameters<double>& p);

}  // namespace hip::identify
