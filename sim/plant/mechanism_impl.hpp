// sim/plant/mechanism_impl.hpp: Mechanism's state: the Simbody system of the mechanism and the
// storage of its integrators (mechanism.hpp; built in mechanism.cpp, integrated in
// mechanism_integrators.cpp). Internal to sim/plant; only files compiled as C++17 include it.
#pragma once

#include <Simbody.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/LU>
#include <array>
#include <memory>
#include <vector>

#include "sim/plant/friction.hpp"
#include "sim/plant/mechanism.hpp"
#include "sim/plant/simtk_geometry.hpp"

namespace hip::sim {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using geometry::PinFrames;

struct Mechanism::Impl {
  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter{system};
  SimTK::GeneralForceSubsystem forces{system};
  SimTK::Force::DiscreteForces motor_torques{forces, matter};
  std::array<SimTK::MobilizedBody::Pin, 3> proximal;
  std::array<SimTK::MobilizedBody::Pin, 3> distal;
  SimTK::MobilizedBody::Pin platform;
  std::array<PinFrames, 3> proximal_frames, distal_frames;
  PinFrames platform_frames;
  std::unique_ptr<SimTK::Integrator> integrator;  // merson, simbody_rk3_fixed
  MechanismOptions options;
  SimTK::State default_state;
  Vector3d applied = Vector3d::Zero();  // motor torques currently in the state
  std::array<double, 3> ratio{};

  // Fixed-step integrators (rk4, rkn4_reduced): the state they advance in place and their stage
  // storage, sized once in set_pose so that a step allocates nothing.
  SimTK::State state;
  SimTK::Vector q0, u0, qsum, usum, kq, ku;
  Vector3d last_stage_theta_ddot = Vector3d::Zero();
  long steps = 0, evaluations = 0, projections = 0;

  // rkn4_reduced: the copy of the state with the four closures disabled that the evaluations run
  // on, the closures (to disable them there), and the platform axes s_i in the platform frame.
  SimTK::State tree;
  std::array<SimTK::Constraint, 4> loops;
  Eigen::Matrix3d s_local;

  // rkn4_reduced's the applied forces it gives Simbody's inverse dynamics
  // (gravity on each body's centre of mass, the gear and friction torques of GearAndFriction), the
  // u indices of the motor (independent) and passive pins, and operator scratch, sized in set_pose.
  struct GravityBody {
    SimTK::MobilizedBody body;
    std::size_t index;  // in Closures::r
    double mass;
    SimTK::Vec3 com;  // in the body frame
  };
  std::vector<GravityBody> gravity_bodies;
  SimTK::Vec3 gravity{0.0};
  std::array<ShaftFriction, 3> friction{};
  PinStops stops{};
  std::array<double, 3> efficiency{};
  std::array<int, 3> u_motor{};
  std::array<int, 7> pin_u{};  // u index of proximal 1-3, distal 1-3, platform
  std::array<int, 4> u_passive{}, q_passive{};
  SimTK::Vector mob_forces, s0_u, residual, s_col, m_s_col;
  SimTK::Vector_<SimTK::SpatialVec> body_forces;

  // The four closures at `tree` (realized to Velocity): G udot + bias = 0 at the acceleration level
  // (the passive rates of reduced_accelerations), position errors a.d and velocity errors G u.
  struct Closures {
    Eigen::Matrix<double, 4, 7> g;
    Eigen::Vector4d bias, position_error, velocity_error;
    std::array<Matrix3d, 7> r;  // body rotations: proximal 1-3, distal 1-3, platform
  };
  // settle_on_loops' closures at the state it leaves realized, for the next step's first stage.
  Closures settled{};
  bool settled_valid = false;
  void closures(Closures& c) const;
  void reduced_accelerations(bool same_positions);
  void settle_on_loops();
  bool reduced() const { return options.integrator == MechanismIntegrator::rkn4_reduced; }
  using Vec7 = Eigen::Matrix<double, 7, 1>;
  // What reduced_accelerations keeps from its last evaluation for one at the same positions.
  Eigen::Matrix<double, 7, 3> s_full = Eigen::Matrix<double, 7, 3>::Zero();
  Eigen::PartialPivLU<Eigen::Matrix4d> g_p_lu;
  Eigen::LLT<Matrix3d> reduced_mass_llt;
  Vec7 reduced_evaluation(bool same_positions);
  void write_tree(const Vec7* q, const Vec7& u);
  void reduced_step_to(double h);

  bool fixed_step() const { return options.integrator == MechanismIntegrator::rk4 || reduced(); }
  const SimTK::State& current() const {
    return reduced() ? tree : (fixed_step() ? state : integrator->getState());
  }
  // The constrained state at current(): rkn4_reduced integrates `tree`, so `state` takes its time,
  // q and u before a constrained evaluation (accelerations(), theta_ddot()).
  SimTK::State& constrained() {
    if (reduced()) {
      state.updTime() = tree.getTime();
      state.updQ() = tree.getQ();
      state.updU() = tree.getU();
    }
    return state;
  }
  // One constrained forward-dynamics evaluation at (t, q0 + c kq, u0 + c ku) (c = 0: at q0, u0):
  // leaves qdot, udot in kq, ku and adds w times them to qsum, usum.
  void stage(double t, double c, double w);
  void fixed_step_to(double h);
  void project();
};

}  // namespace hip::sim
