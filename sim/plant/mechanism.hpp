// sim/plant/mechanism.hpp: the 3-RRR spherical parallel mechanism as a constrained multibody
// system on Simbody, independent of firmware/model's dynamics (which it is tested against).
//
// Bodies (all rotate about the centre O; every mobilizer is a pin through O):
//   Ground -> proximal_i   pin about the signed motor axis N_i     (i = 1, 2, 3)
//   proximal_i -> distal_i pin about P_i                            (i = 1, 2, 3)
//   distal_1 -> platform   pin about S_1; payload welded to the platform
// Chains 2 and 3 close on the platform with two Constraint::ConstantAngle each: the platform's
// axis s_i stays perpendicular to the distal link's P_i and P_i x S_i axes, i.e. parallel to the
// distal link's S_i axis: exactly a revolute joint about S_i, since no body translates (point
// constraints would be redundant). 7 mobilities - 4 constraints = 3 degrees of freedom.
// Body frames are firmware/model/body_frames.hpp's (proximal [N_i, P_i, N_i x P_i] with eq. 2's
// N_3 = +e_z, so the pin of proximal 3 turns about its -x axis; distal [P_i, S_i, P_i x S_i];
// platform and payload R(q)); the full inertia tensors and centres of mass of Parameters are used
// as given. The motor rotor (with coupling and gear, N^2 J_rotor) is added
// to the proximal link about its pin axis: the proximal link only turns about N_i, so that is the
// rotor's kinetic energy exactly.
//
// Engine choice (checked on this mechanism, tests/plant): Simbody, because its constraints keep
// the loops exact (loop closure, energy drift of free motion, released-from-rest motor angles
// against an exact minimal-coordinate integration of firmware/model, holding torques against the
// model's gravity term). MuJoCo (the sim/mujoco cross-check) is faster, but its soft loop closure
// puts the accelerations visibly off and drifts: no exact plant. Simbody's price is speed: its
// constrained forward-dynamics evaluation is costly, so the plant steps the mechanism once per
// 1 ms interval (plant.hpp) with a fixed-step RK4 in its Runge-Kutta-Nystrom form whose
// evaluations use Simbody's tree kinematics, inverse dynamics and M v products in the three
// motor coordinates (rkn4_reduced; why, and the other integrators: mechanism_integrators.cpp).
#pragma once

#include <array>
#include <memory>

namespace SimTK {
class State;
}

#include <Eigen/Core>

#include "firmware/model/parameters.hpp"
#include "sim/plant/friction.hpp"
#include "sim/plant/pin_stop.hpp"

namespace hip::sim {

// How the mechanism is integrated over each step(dt) (side by side in bench_plant; the choice is
// explained in mechanism_integrators.cpp's header).
enum class MechanismIntegrator {
  rk4,     // classical Runge-Kutta, fixed steps of at most max_step, loops projected at each step's
           // end
  merson,  // Simbody's error-controlled Runge-Kutta-Merson at `accuracy` (the first plant's
           // integrator)
  simbody_rk3_fixed,  // Simbody's RungeKutta3Integrator with a fixed step of max_step
  // The Runge-Kutta-Nystrom form of RK4 (q'' = f(q, q'), fourth order, 4 evaluations, the middle
  // two at the same positions) with each evaluation in the three motor coordinates on the tree
  // (no Simbody constraint and no Simbody force evaluation in the stages): Simbody realizes the
  // tree's kinematics (Stage::Velocity) and gives its inverse dynamics and M times vectors; the
  // closures' G and bias, written out for the ConstantAngle loops, give the passive rates; the
  // passive joints alone are moved back onto the loops when off (mechanism.cpp). The default: why
  // and figures there.
  rkn4_reduced,
};

struct MechanismOptions {
  MechanismIntegrator integrator = MechanismIntegrator::rkn4_reduced;
  // Longest fixed step (s) for the fixed-step integrators; step(dt) takes ceil(dt / max_step)
  // steps.
  double max_step = 1e-3;
  // Relative accuracy of the Runge-Kutta-Merson integrator (Simbody's error norm). At 1e-6 the
  // released-from-rest motion stays within 1e-11 rad of an exact reference (tests/plant) and the
  // integrator takes about one step per 1 ms interval; 1e-9 doubles the steps for no visible gain.
  double accuracy = 1e-6;
  // Position/velocity constraint tolerance for projection (rad for the ConstantAngle loops).
  double constraint_tolerance = 1e-11;
  // Friction per motor shaft (motor side) and the transmission it is seen through.
  std::array<ShaftFriction, 3> friction{};
  bool gravity = true;
  // The proximal links' mechanical stops (pin_stop.hpp), off unless enabled.
  PinStops stops{};
};

struct MechanismEnergy {
  double kinetic = 0.0;    // J
  double potential = 0.0;  // J, gravity, zero at the height of O
};

class Mechanism {
 public:
  using Vec3 = Eigen::Vector3d;

  Mechanism(const model::Parameters<double>& p, const MechanismOptions& options);
  ~Mechanism();
  Mechanism(const Mechanism&) = delete;
  Mechanism& operator=(const Mechanism&) = delete;

  // Puts the mechanism at platform pose q with rates qdot (paper eq. 4 angles), time 0. The
  // motor angles come from the closed-form inverse kinematics, the distal and platform pin angles
  // from the axis geometry, the joint rates from omega_platform = E(q) qdot solved along each
  // chain, then everything is projected onto the constraints. Throws std::invalid_argument with
  // one line naming the problem if q is singular or outside the reachable set.
  void set_pose(const Vec3& q, const Vec3& qdot);

  // Advances by dt with the motor shaft torques held constant. They reach the proximal pins
  // through the gear: N tau_motor, with the gear's loss and the shaft friction (GearAndFriction in
  // mechanism.cpp) evaluated continuously from the speeds.
  void step(double dt, const Vec3& motor_torques);

  // Link accelerations thetaddot at the current state if these motor torques were applied
  // (gravity, gear loss and friction included); the state is not changed.
  Vec3 accelerations(const Vec3& motor_torques) const;

  double time() const;
  Vec3 theta() const;       // rad, proximal pin angles (link side)
  Vec3 theta_dot() const;   // rad/s
  Vec3 theta_ddot() const;  // rad/s^2 at the current state under the torques last applied
  Vec3 q() const;           // platform pose from the platform body's rotation (eq. 4 angles)
  Eigen::Matrix3d platform_rotation() const;
  // Largest loop-closure error, rad: the angle between the platform's s_i and distal_i's S_i
  // axis (chains 2, 3), and asin|P_i . S_i| of eq. 6 (all chains), whichever is larger.
  double loop_closure_error() const;
  MechanismEnergy energy() const;
  // Integrator work since construction (for the benchmark): accepted steps and right-hand sides.
  long integrator_steps() const;
  // Constrained forward-dynamics evaluations (realize(Acceleration)) since construction, and
  // position projections (projectQ) that were needed.
  long evaluations() const;
  long projections() const;
  // theta_ddot() for the interval prediction of plant.hpp, without a fresh evaluation where the
  // integrator already has one: the fixed-step integrators' last stage (rk4: at q0 + h k3, the
  // end state to O(h^2)) under the torques last applied. Merson and RK3:
  // exactly theta_ddot().
  Vec3 predicted_theta_ddot() const;

 private:
  void set_gear_torques(SimTK::State& s, const Vec3& motor_torques) const;

  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hip::sim
