// sim/plant/mechanism.cpp: builds and integrates the Simbody model described in mechanism.hpp.
// Geometry (axes at the home pose, signs) comes from firmware/model/kinematics.hpp through
// chain_pose.hpp, so that plant and controller agree on conventions; nothing of firmware/model's
// dynamics is used here. Compiled as C++17: Simbody 3.7's headers are not C++20-clean (see
// chain_pose.hpp and sim/plant/CMakeLists.txt).
//
// Integrator choice (MechanismIntegrator; bench_plant prints them side by side, CPU time, plant at
// 0.1 ms exchange steps under current demands stepped at 1 ms, leg payload; absolute figures from
// a 2-core machine shared by 6-8 jobs, so they are pessimistic; ratios from one run, 1 s simulated;
// instructions from valgrind --tool=callgrind on `bench_plant S default`, per simulated ms as the
// difference of S = 0.2 and 0.1, which is repeatable to the instruction):
//   rkn4_reduced, the default (since session 2): 385,000 instructions per ms (2.4x fewer), 19.1-21.3x
//     real time in bench_plant beside 7.7-10.6x for rk4_tree_schur in the same runs (2.0-2.5x);
//     bench_runner's plant alone 22.5-27x at load 9-11 (8.9x before, quiet). What it does and why:
//     - each evaluation realizes the tree (loops disabled) only to Stage::Velocity and takes
//       Simbody's O(n) operators: one inverse dynamics (calcResidualForceIgnoringConstraints) and
//       three M v products (multiplyByM) for the 3x3 reduced mass matrix in the motor coordinates
//       (reduced_accelerations); no realize(Dynamics/Acceleration), no force subsystem, no
//       M^-1 columns (rk4_tree_schur: 4 multiplyByMInv and a Schur solve per stage);
//     - the Runge-Kutta-Nystrom form of RK4 (same order, 4 evaluations) puts its 2nd and 3rd
//       evaluation at the same positions, so the 3rd realizes only velocities and reuses S and
//       the reduced mass matrix: three position realizations per step instead of four;
//     - one State: the step's end state, realized once, is both the closure check and the next
//       step's first evaluation (rk4_tree_schur realized it a second time in the constrained
//       State to project); the closures are corrected on the passive pins only when a loop is off
//       by more than the tolerance (0.08 corrections per ms at 1e-9 rad, see settle_on_loops);
//     - the payload is merged into the platform body (one body fewer in every Simbody pass).
//     Measured steps: rk4_tree_schur 925,000 instructions per ms; the same RK4 on the reduced
//     evaluation 508,000; Nystrom form 430,000; shared body reads and cached closures 385,000.
//     Accuracy (tests/plant): passive energy drift 4.9e-15 relative over 10 s, loops 5.7e-15 rad;
//     released from rest 4.4e-12 rad from the exact reference over 0.5 s; open loop along eq. 36
//     1.97e-4 rad over 1 s; statics 2.4e-15 relative; multirate vs every step 3.08e-5 rad, 1 count.
//     Tried and dropped: Ralston's 3-stage RK3 on the same evaluation (3 evaluations per ms,
//     ~20 % cheaper) fails the multirate test (6.0e-4 rad, 7 counts, vs 1e-4) and needed a loop
//     correction at nearly every step; Baumgarte stabilisation of the closures (a = 20..400 /s)
//     made corrections more frequent, not less; calcM instead of three multiplyByM costs more.
//     What is left (callgrind, per ms): ~205,000 in Simbody's realize(Position, Velocity) of the
//     tree (Debian's build: non-inlined SimTK small-matrix code and a dynamic_cast per cache
//     access), ~55,000 in the 4 inverse dynamics, ~55,000 in the 9 M v products; the rest is ours.
//   rk4_tree_schur (the default before): own RK4, each stage Simbody's tree realize(Acceleration)
//     plus the loops' 4x4 Schur complement; 10.5-12x on the loaded machine of session 1, 8.9-9.4x
//     quiet; with 2 ms intervals 17-18x, but that averages the drives' 1 ms torque steps over 2 ms.
//   own RK4, Simbody's constrained realize(Acceleration) per stage: 5.1-5.6x;
//   own Heun (RK2): 7.9x, fails the multirate test (4.3e-4 rad vs 1e-4);
//   Simbody RK3, fixed 1 ms: 2.5-4.9x; Simbody RK-Merson 1e-6 (the first plant): 3.3-3.7x.
// Why Simbody's constrained evaluation is slow (callgrind): ~60 % of its realize(Acceleration) is
// calcGMInvGt, which forms G M^-1 G^T column by column through the generic constraint operators
// (multiplyByPVA, a dynamic_cast and a cache lookup per constrained-body access); Debian's Simbody
// is built without NDEBUG, so its debug bookkeeping runs too. The closures' G and bias (two
// ConstantAngle per loop) are written out in closures(); Simbody's own ConstantAngle constraints
// stay in the system for set_pose's projection and the constrained queries (accelerations(),
// theta_ddot()), so the tree evaluation is checked against them (tests/plant, statics).
#include "sim/plant/mechanism.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Simbody.h>

#include "sim/plant/chain_pose.hpp"

namespace hip::sim {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

SimTK::Vec3 to_simtk(const Vector3d& v) { return SimTK::Vec3(v(0), v(1), v(2)); }

SimTK::Mat33 to_simtk(const Matrix3d& m) {
  SimTK::Mat33 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = m(i, j);
  return r;
}

Matrix3d to_eigen(const SimTK::Mat33& m) {
  Matrix3d r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = m(i, j);
  return r;
}

Matrix3d frame(const Vector3d& x, const Vector3d& y) {
  Matrix3d r;
  r.col(0) = x;
  r.col(1) = y;
  r.col(2) = x.cross(y);
  return r;
}

// Mass properties about the body origin O from Parameters' (mass, com, inertia about the com),
// plus an optional axisymmetric rotor (axial inertia `rotor`, about body axis `rotor_axis`).
SimTK::MassProperties mass_properties(const model::RigidBody<double>& b, double rotor = 0.0,
                                      const Vector3d& rotor_axis = Vector3d::UnitX()) {
  const Vector3d c = b.com;
  Matrix3d i_o = b.inertia + b.mass * (c.squaredNorm() * Matrix3d::Identity() - c * c.transpose());
  // A thin disc: axial J, transverse J/2 (a physically valid tensor; only the axial part enters
  // the motion of a body that turns about that axis alone).
  i_o += rotor * (rotor_axis * rotor_axis.transpose() +
                  0.5 * (Matrix3d::Identity() - rotor_axis * rotor_axis.transpose()));
  // Simbody accepts zero mass only with a zero centre of mass offset.
  const SimTK::Vec3 com = b.mass > 0.0 ? to_simtk(c) : SimTK::Vec3(0);
  return SimTK::MassProperties(b.mass, com, SimTK::Inertia(to_simtk(i_o)));
}

// Pin frames for a body whose home orientation in ground is r_gb0 on a parent at r_gp0, turning
// about `axis_b` (in the body frame). The pin angle is 0 at the home pose.
struct PinFrames {
  Matrix3d r_pf;  // F in the parent
  Matrix3d r_bm;  // M in the body
};

PinFrames pin_frames(const Matrix3d& r_gp0, const Matrix3d& r_gb0, const Vector3d& axis_b) {
  PinFrames f;
  f.r_bm = to_eigen(SimTK::Rotation(SimTK::UnitVec3(to_simtk(axis_b)), SimTK::ZAxis).asMat33());
  f.r_pf = r_gp0.transpose() * r_gb0 * f.r_bm;
  return f;
}

// The pin angle that puts the body at r_gb on a parent at r_gp: R_FM = Rz(angle).
double pin_angle(const PinFrames& f, const Matrix3d& r_gp, const Matrix3d& r_gb) {
  const Matrix3d r_fm = f.r_pf.transpose() * r_gp.transpose() * r_gb * f.r_bm;
  return std::atan2(r_fm(1, 0), r_fm(0, 0));
}

SimTK::Transform pin_transform(const Matrix3d& r) {
  return SimTK::Transform(SimTK::Rotation(to_simtk(r), true), SimTK::Vec3(0));
}

// The gear's loss and the smooth shaft friction of the three motors, evaluated continuously from
// the pin speeds so that the integrator sees them as the smooth velocity-dependent forces they are
// (sampling them per exchange step would turn their ~1 ms time constants into a stiff ZOH error).
// The discrete force on each proximal pin is the loss-free gear torque N tau_motor; this adds
//   N tau_motor (eta^flow - 1) - N f(omega_motor) / eta,
// flow = sign(tau_motor) tanh(omega_motor / omega_s): +1 motor drives the load (link gets N eta
// tau), -1 load drives the motor (N tau / eta), continuous through 0, loss-free at standstill
// (a held load is then inside the real gear's static friction band instead of chattering between
// eta and 1/eta); friction always takes power from the load, so the gear's loss adds to it.
// GearAndFriction's torque on one proximal pin beyond the loss-free gear torque `ideal` = N tau_motor.
double gear_loss_and_friction(double ideal, double omega_motor, const ShaftFriction& friction, double ratio,
                              double efficiency) {
  double t = -ratio / efficiency * friction_torque(friction, omega_motor);
  if (efficiency != 1.0) {
    const double sign = ideal > 0.0 ? 1.0 : (ideal < 0.0 ? -1.0 : 0.0);
    const double flow = sign * std::tanh(omega_motor / friction.smoothing_speed);
    t += ideal * (std::pow(efficiency, flow) - 1.0);
  }
  return t;
}

class GearAndFriction : public SimTK::Force::Custom::Implementation {
 public:
  GearAndFriction(std::array<SimTK::MobilizedBody, 3> proximal, SimTK::Force::DiscreteForces gear_torques,
                  std::array<ShaftFriction, 3> friction, std::array<double, 3> ratio,
                  std::array<double, 3> efficiency)
      : proximal_(proximal),
        gear_torques_(gear_torques),
        friction_(friction),
        ratio_(ratio),
        efficiency_(efficiency) {}

  void calcForce(const SimTK::State& s, SimTK::Vector_<SimTK::SpatialVec>&, SimTK::Vector_<SimTK::Vec3>&,
                 SimTK::Vector& mobility_forces) const override {
    for (std::size_t i = 0; i < 3; ++i) {
      const double omega_motor = ratio_[i] * proximal_[i].getOneU(s, 0);
      const double ideal = efficiency_[i] != 1.0
                               ? gear_torques_.getOneMobilityForce(s, proximal_[i], SimTK::MobilizerUIndex(0))
                               : 0.0;
      const double t = gear_loss_and_friction(ideal, omega_motor, friction_[i], ratio_[i], efficiency_[i]);
      proximal_[i].applyOneMobilityForce(s, SimTK::MobilizerUIndex(0), t, mobility_forces);
    }
  }
  SimTK::Real calcPotentialEnergy(const SimTK::State&) const override { return 0.0; }

 private:
  std::array<SimTK::MobilizedBody, 3> proximal_;
  SimTK::Force::DiscreteForces gear_torques_;
  std::array<ShaftFriction, 3> friction_;
  std::array<double, 3> ratio_;
  std::array<double, 3> efficiency_;
};

}  // namespace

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

  // Fixed-step integrators (rk4, heun): the state they advance in place and their stage storage,
  // sized once in set_pose so that a step allocates nothing.
  SimTK::State state;
  SimTK::Vector q0, u0, qsum, usum, kq, ku;
  Vector3d last_stage_theta_ddot = Vector3d::Zero();
  long steps = 0, evaluations = 0, projections = 0;

  // rk4_tree_schur: the copy of the state with the four closures disabled that the stages are
  // evaluated on, the closures (to disable them there), scratch for multiplyByMInv, and the
  // platform axes s_i in the platform frame.
  SimTK::State tree;
  std::array<SimTK::Constraint, 4> loops;
  SimTK::Vector mv_in, mv_out;
  Eigen::Matrix3d s_local;

  // rkn4_reduced (also evaluated on `tree`): the applied forces it gives Simbody's inverse dynamics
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
  std::array<double, 3> efficiency{};
  std::array<int, 3> u_motor{};
  std::array<int, 7> pin_u{};  // u index of proximal 1-3, distal 1-3, platform
  std::array<int, 4> u_passive{}, q_passive{};
  SimTK::Vector mob_forces, s0_u, residual, s_col, m_s_col;
  SimTK::Vector_<SimTK::SpatialVec> body_forces;

  // The four closures at `tree` (realized to Velocity): G udot + bias = 0 at the acceleration level
  // (add_loop_accelerations), position errors a.d and velocity errors G u.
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

  bool fixed_step() const {
    return options.integrator == MechanismIntegrator::rk4 || options.integrator == MechanismIntegrator::heun ||
           options.integrator == MechanismIntegrator::rk4_tree_schur || reduced();
  }
  bool schur() const { return options.integrator == MechanismIntegrator::rk4_tree_schur; }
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
  void add_loop_accelerations();
  void fixed_step_to(double h);
  void project();
};

void Mechanism::Impl::stage(double t, double c, double w) {
  SimTK::State& e = schur() ? tree : state;
  e.updTime() = t;
  SimTK::Vector& q = e.updQ();
  for (int i = 0; i < q.size(); ++i) q[i] = q0[i] + c * kq[i];
  SimTK::Vector& u = e.updU();
  for (int i = 0; i < u.size(); ++i) u[i] = u0[i] + c * ku[i];
  system.realize(e, SimTK::Stage::Acceleration);
  ++evaluations;
  const SimTK::Vector& qdot = e.getQDot();
  for (int i = 0; i < q.size(); ++i) {
    kq[i] = qdot[i];
    qsum[i] += w * kq[i];
  }
  const SimTK::Vector& udot = e.getUDot();
  for (int i = 0; i < u.size(); ++i) ku[i] = udot[i];
  if (schur()) add_loop_accelerations();
  for (int i = 0; i < u.size(); ++i) usum[i] += w * ku[i];
  for (std::size_t i = 0; i < 3; ++i)
    last_stage_theta_ddot(static_cast<int>(i)) = ku[proximal[i].getFirstUIndex(e)];
}

// The loop closures on the tree's accelerations ku (in place): all bodies turn about O, pin k
// about its ground axis h_k, so body b turns at w_b = J_b u (J_b: the h_k of b and its
// ancestors) and accelerates at J_b udot + sum (w_parent(k) x h_k) u_k. A closure keeps the
// platform axis a perpendicular to the distal axis d: a.d = 0, whose second derivative is
//   G udot + bias = 0,  G = (a x d)^T (J_p - J_d),
//   bias = (a x d).(sum_p - sum_d of (w_parent x h) u) + (w_p - w_d).((w_p x a) x d + a x (w_d x d)).
// The multipliers solve (G M^-1 G^T) lambda = -(G udot_tree + bias); udot = udot_tree + M^-1 G^T lambda.
void Mechanism::Impl::closures(Closures& c) const {
  const SimTK::State& e = tree;
  struct Pin {
    Vector3d h, w_parent;
    int u;
  };
  // Each body's rotation and angular velocity read once (every Simbody accessor is a cache lookup).
  const auto vec = [](const SimTK::Vec3& v) { return Vector3d(v[0], v[1], v[2]); };
  std::array<Matrix3d, 7>& r = c.r;
  std::array<Vector3d, 7> w;
  for (std::size_t b = 0; b < 7; ++b) {
    const SimTK::MobilizedBody& body = b < 3 ? SimTK::MobilizedBody(proximal[b])
                                             : (b < 6 ? SimTK::MobilizedBody(distal[b - 3]) : SimTK::MobilizedBody(platform));
    r[b] = to_eigen(body.getBodyRotation(e).asMat33());
    w[b] = vec(body.getBodyAngularVelocity(e));
  }
  Eigen::Matrix<double, 7, 1> u_now;
  for (int j = 0; j < 7; ++j) u_now(j) = e.getU()[j];
  const auto pin = [&](std::size_t b, const PinFrames& f, const Vector3d& w_parent) {
    return Pin{r[b] * f.r_bm.col(2), w_parent, pin_u[b]};
  };
  const Vector3d& w_p0 = w[0];
  const Vector3d& w_d0 = w[3];
  const Vector3d& w_p = w[6];
  const Matrix3d& r_p = r[6];
  const std::array<Pin, 3> platform_chain = {pin(0, proximal_frames[0], Vector3d::Zero()),
                                             pin(3, distal_frames[0], w_p0), pin(6, platform_frames, w_d0)};
  c.g.setZero();
  int row = 0;
  for (std::size_t i = 1; i < 3; ++i) {
    const Vector3d& w_prox = w[i];
    const Vector3d& w_d = w[3 + i];
    const Matrix3d& r_d = r[3 + i];
    const std::array<Pin, 2> distal_chain = {pin(i, proximal_frames[i], Vector3d::Zero()),
                                             pin(3 + i, distal_frames[i], w_prox)};
    const Vector3d a = r_p * s_local.col(static_cast<int>(i));
    for (int axis : {0, 2}) {
      const Vector3d d = r_d.col(axis);
      const Vector3d n = a.cross(d);
      double b = (w_p - w_d).dot((w_p.cross(a)).cross(d) + a.cross(w_d.cross(d)));
      for (const Pin& k : platform_chain) {
        c.g(row, k.u) += n.dot(k.h);
        b += n.dot(k.w_parent.cross(k.h)) * u_now(k.u);
      }
      for (const Pin& k : distal_chain) {
        c.g(row, k.u) -= n.dot(k.h);
        b -= n.dot(k.w_parent.cross(k.h)) * u_now(k.u);
      }
      c.bias(row) = b;
      c.position_error(row) = a.dot(d);
      c.velocity_error(row) = n.dot(w_p - w_d);
      ++row;
    }
  }
}

void Mechanism::Impl::add_loop_accelerations() {
  const SimTK::State& e = tree;
  Closures c;
  closures(c);
  const Eigen::Matrix<double, 4, 7>& g = c.g;
  const Eigen::Vector4d& bias = c.bias;
  Eigen::Matrix<double, 7, 4> minv_gt;
  for (int r = 0; r < 4; ++r) {
    for (int j = 0; j < 7; ++j) mv_in[j] = g(r, j);
    matter.multiplyByMInv(e, mv_in, mv_out);
    for (int j = 0; j < 7; ++j) minv_gt(j, r) = mv_out[j];
  }
  Eigen::Matrix<double, 7, 1> udot_tree;
  for (int j = 0; j < 7; ++j) udot_tree(j) = ku[j];
  const Eigen::Matrix4d schur_complement = g * minv_gt;
  const Eigen::Vector4d lambda = schur_complement.llt().solve(-(g * udot_tree + bias));
  const Eigen::Matrix<double, 7, 1> udot = udot_tree + minv_gt * lambda;
  for (int j = 0; j < 7; ++j) ku[j] = udot(j);
}

// The constrained accelerations at `tree` (realized to Velocity) into ku, in the motor
// coordinates: u = S thetadot + s0 with S, s0 from the closures (passive rates
// u_p = -G_p^-1 G_m u_m, G_p the closures' 4x4 block on the passive pins, regular away from the
// mechanism's singular poses), so G udot + bias = 0 for every thetaddot, and
//   (S^T M S) thetaddot = -S^T (M s0 + c(q, u) - f),
// whose right side is Simbody's inverse dynamics at udot = s0 (one call) and whose 3x3 matrix
// takes three products M S e_k (multiplyByM). No Simbody force evaluation: the applied f is
// gravity at each body's centre of mass (the same field as the system's Force::UniformGravity) and
// the gear and friction torques of GearAndFriction on the motor pins.
void Mechanism::Impl::reduced_accelerations(bool same_positions) {
  const SimTK::State& e = tree;
  Closures c;
  if (settled_valid)
    c = settled;
  else
    closures(c);
  settled_valid = false;
  if (!same_positions) {
    // S and the reduced mass matrix depend on the positions only.
    Eigen::Matrix<double, 4, 3> g_m;
    Eigen::Matrix4d g_p;
    for (int k = 0; k < 3; ++k) g_m.col(k) = c.g.col(u_motor[static_cast<std::size_t>(k)]);
    for (int k = 0; k < 4; ++k) g_p.col(k) = c.g.col(u_passive[static_cast<std::size_t>(k)]);
    g_p_lu.compute(g_p);
    const Eigen::Matrix<double, 4, 3> s_p = -g_p_lu.solve(g_m);
    for (std::size_t k = 0; k < 3; ++k) s_full(u_motor[k], static_cast<int>(k)) = 1.0;
    for (std::size_t k = 0; k < 4; ++k) s_full.row(u_passive[k]) = s_p.row(static_cast<int>(k));
    Eigen::Matrix<double, 7, 3> m_s;
    for (int k = 0; k < 3; ++k) {
      Eigen::Map<Vec7>(s_col.updContiguousScalarData()) = s_full.col(k);
      matter.multiplyByM(e, s_col, m_s_col);
      m_s.col(k) = Eigen::Map<const Vec7>(m_s_col.getContiguousScalarData());
    }
    reduced_mass_llt.compute(s_full.transpose() * m_s);
    body_forces = SimTK::SpatialVec(SimTK::Vec3(0.0), SimTK::Vec3(0.0));
    for (const GravityBody& b : gravity_bodies) {
      const SimTK::Vec3 force = b.mass * gravity;
      const Vector3d com = c.r[b.index] * Vector3d(b.com[0], b.com[1], b.com[2]);
      body_forces[b.body.getMobilizedBodyIndex()] = SimTK::SpatialVec(to_simtk(com) % force, force);
    }
  }
  const Eigen::Vector4d s0_p = -g_p_lu.solve(c.bias);
  Vec7 s0_full = Vec7::Zero();
  for (std::size_t k = 0; k < 4; ++k) s0_full(u_passive[k]) = s0_p(static_cast<int>(k));

  double* const f = mob_forces.updContiguousScalarData();
  for (int j = 0; j < 7; ++j) f[j] = 0.0;
  for (std::size_t i = 0; i < 3; ++i) {
    const double omega_motor = ratio[i] * e.getU()[u_motor[i]];
    const double ideal = ratio[i] * applied(static_cast<int>(i));
    f[u_motor[i]] = ideal + gear_loss_and_friction(ideal, omega_motor, friction[i], ratio[i], efficiency[i]);
  }
  Eigen::Map<Vec7>(s0_u.updContiguousScalarData()) = s0_full;
  matter.calcResidualForceIgnoringConstraints(e, mob_forces, body_forces, s0_u, residual);
  const Vec7 r = Eigen::Map<const Vec7>(residual.getContiguousScalarData());
  const Vector3d theta_ddot = reduced_mass_llt.solve(-(s_full.transpose() * r));
  const Vec7 udot = s_full * theta_ddot + s0_full;
  for (int j = 0; j < 7; ++j) ku[j] = udot(j);
}

Mechanism::Impl::Vec7 Mechanism::Impl::reduced_evaluation(bool same_positions) {
  system.realize(tree, SimTK::Stage::Velocity);
  reduced_accelerations(same_positions);
  ++evaluations;
  Vec7 a;
  for (int j = 0; j < 7; ++j) a(j) = ku[j];
  return a;
}

// Writes q (unless null: the positions stay, and so does their realization) and u.
void Mechanism::Impl::write_tree(const Vec7* q, const Vec7& u) {
  settled_valid = false;
  if (q != nullptr) {
    SimTK::Vector& tq = tree.updQ();
    for (int j = 0; j < 7; ++j) tq[j] = (*q)(j);
  }
  SimTK::Vector& tu = tree.updU();
  for (int j = 0; j < 7; ++j) tu[j] = u(j);
}

// One rkn4_reduced step (Abramowitz & Stegun 25.5.20, Nystrom's fourth-order method for
// q'' = f(t, q, q'); all mobilizers are pins, so qdot = u exactly):
//   A1 = f(q0, u0), A2 = f(q0 + h/2 u0 + h^2/8 A1, u0 + h/2 A1), A3 = f(same q, u0 + h/2 A2),
//   A4 = f(q0 + h u0 + h^2/2 A3, u0 + h A3),
//   q1 = q0 + h u0 + h^2/6 (A1 + A2 + A3),  u1 = u0 + h/6 (A1 + 2 A2 + 2 A3 + A4).
// The classical RK4 evaluates at four different positions; here the third shares the second's, so
// it costs a velocity realization and an inverse dynamics, without realizing positions or forming
// the reduced mass matrix again; A1 is at the state settle_on_loops realized. A4 (at q1 to O(h^3))
// serves the interval prediction.
void Mechanism::Impl::reduced_step_to(double h) {
  const double t0 = tree.getTime();
  Vec7 q0v, u0v;
  for (int j = 0; j < 7; ++j) {
    q0v(j) = tree.getQ()[j];
    u0v(j) = tree.getU()[j];
  }
  const Vec7 a1 = reduced_evaluation(false);
  const Vec7 q2 = q0v + 0.5 * h * u0v + (h * h / 8.0) * a1;
  // Nothing in the tree's evaluation depends on time, so the stages leave it at t0 (setting it
  // would invalidate Simbody's Time stage and cost a realization of it per stage).
  write_tree(&q2, u0v + 0.5 * h * a1);
  const Vec7 a2 = reduced_evaluation(false);
  write_tree(nullptr, u0v + 0.5 * h * a2);
  const Vec7 a3 = reduced_evaluation(true);
  const Vec7 q4 = q0v + h * u0v + (h * h / 2.0) * a3;
  write_tree(&q4, u0v + h * a3);
  const Vec7 a4 = reduced_evaluation(false);
  for (std::size_t i = 0; i < 3; ++i) last_stage_theta_ddot(static_cast<int>(i)) = a4(u_motor[i]);
  const Vec7 q1 = q0v + h * u0v + (h * h / 6.0) * (a1 + a2 + a3);
  tree.updTime() = t0 + h;
  write_tree(&q1, u0v + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4));
  settle_on_loops();
  ++steps;
}

// rkn4_reduced, at each step's end: realizes the new state (the next step's first stage uses it as
// it is) and, only where a closure is off by more than the tolerance, moves the passive pins back
// onto the loops (Newton on G_p; the motor angles and rates, which encoders and drives see, are
// left alone) and realizes again. Positions are held to constraint_tolerance (rad); velocities to
// constraint_tolerance / max_step (rad/s), the rate that moves a loop by the tolerance in one step:
// RK4 leaves G u at a few 1e-10 rad/s after each step, so a 1e-9 rad/s bound would correct the rates
// (one more realization) at nearly every step for nothing the positions would show.
void Mechanism::Impl::settle_on_loops() {
  const double position_tol = options.constraint_tolerance;
  const double velocity_tol = options.constraint_tolerance / options.max_step;
  system.realize(tree, SimTK::Stage::Velocity);
  for (int iteration = 0; iteration < 4; ++iteration) {
    Closures c;
    closures(c);
    const bool off_position = c.position_error.cwiseAbs().maxCoeff() > position_tol;
    if (!off_position && c.velocity_error.cwiseAbs().maxCoeff() <= velocity_tol) {
      settled = c;
      settled_valid = true;
      return;
    }
    Eigen::Matrix4d g_p;
    for (int k = 0; k < 4; ++k) g_p.col(k) = c.g.col(u_passive[static_cast<std::size_t>(k)]);
    const Eigen::PartialPivLU<Eigen::Matrix4d> lu(g_p);
    if (off_position) {
      // a.d has the rate G u, so for pins (qdot = u) its gradient in q is G too.
      const Eigen::Vector4d dq = -lu.solve(c.position_error);
      SimTK::Vector& q = tree.updQ();
      for (std::size_t k = 0; k < 4; ++k) q[q_passive[k]] += dq(static_cast<int>(k));
    }
    const Eigen::Vector4d du = -lu.solve(c.velocity_error);
    SimTK::Vector& u = tree.updU();
    for (std::size_t k = 0; k < 4; ++k) u[u_passive[k]] += du(static_cast<int>(k));
    system.realize(tree, SimTK::Stage::Velocity);
    ++projections;
  }
}

// One fixed step of length h from the (projected) state, then the loops projected back onto
// their manifold: Simbody's projectQ/projectU, only where the error exceeds the tolerance.
void Mechanism::Impl::fixed_step_to(double h) {
  if (reduced()) {
    reduced_step_to(h);
    return;
  }
  SimTK::State& x = state;
  const double t0 = x.getTime();
  q0 = x.getQ();  // same sizes: element copies, no allocation
  u0 = x.getU();
  qsum = 0.0;
  usum = 0.0;
  if (options.integrator != MechanismIntegrator::heun) {
    // Classical RK4: each stage's offset is a multiple of the previous stage's derivative.
    stage(t0, 0.0, h / 6.0);
    stage(t0 + 0.5 * h, 0.5 * h, h / 3.0);
    stage(t0 + 0.5 * h, 0.5 * h, h / 3.0);
    stage(t0 + h, h, h / 6.0);
  } else {
    // Heun: Euler predictor, trapezoidal corrector.
    stage(t0, 0.0, 0.5 * h);
    stage(t0 + h, h, 0.5 * h);
  }
  x.updTime() = t0 + h;
  SimTK::Vector& q = x.updQ();
  for (int i = 0; i < q.size(); ++i) q[i] = q0[i] + qsum[i];
  SimTK::Vector& u = x.updU();
  for (int i = 0; i < u.size(); ++i) u[i] = u0[i] + usum[i];
  project();
  ++steps;
}

void Mechanism::Impl::project() {
  const double tol = options.constraint_tolerance;
  system.realize(state, SimTK::Stage::Position);
  if (state.getNQErr() > 0 && state.getQErr().normInf() > tol) {
    system.projectQ(state, tol);
    ++projections;
  }
  system.realize(state, SimTK::Stage::Velocity);
  if (state.getNUErr() > 0 && state.getUErr().normInf() > tol) system.projectU(state, tol);
}

Mechanism::Mechanism(const model::Parameters<double>& p, const MechanismOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.options = options;
  for (std::size_t i = 0; i < 3; ++i) m.ratio[i] = p.drive[i].gear_ratio;
  const MechanismAxes axes = mechanism_axes();
  const Matrix3d& p0 = axes.p0;
  const Matrix3d& s0 = axes.s0;
  const Matrix3d& s_local = axes.s_local;
  SimTK::MobilizedBody& ground = m.matter.Ground();

  std::array<SimTK::MobilizedBody, 3> proximal_handles;
  std::array<double, 3> ratio{}, efficiency{};
  for (int i = 0; i < 3; ++i) {
    const Vector3d n = axes.n.col(i);
    const model::Drive<double>& d = p.drive[static_cast<std::size_t>(i)];
    ratio[static_cast<std::size_t>(i)] = d.gear_ratio;
    efficiency[static_cast<std::size_t>(i)] = d.gear_efficiency;
    const double rotor = d.gear_ratio * d.gear_ratio * d.rotor_inertia;
    const auto k = static_cast<std::size_t>(i);

    const Matrix3d r_prox0 = frame(n, p0.col(i));
    m.proximal_frames[k] = pin_frames(Matrix3d::Identity(), r_prox0, Vector3d::UnitX());
    SimTK::Body::Rigid prox_body(mass_properties(p.proximal[k], rotor, Vector3d::UnitX()));
    m.proximal[k] = SimTK::MobilizedBody::Pin(ground, pin_transform(m.proximal_frames[k].r_pf),
                                              prox_body, pin_transform(m.proximal_frames[k].r_bm));
    proximal_handles[k] = m.proximal[k];

    const Matrix3d r_dist0 = frame(p0.col(i), s0.col(i));
    m.distal_frames[k] = pin_frames(r_prox0, r_dist0, Vector3d::UnitX());
    SimTK::Body::Rigid dist_body(mass_properties(p.distal[k]));
    m.distal[k] = SimTK::MobilizedBody::Pin(m.proximal[k], pin_transform(m.distal_frames[k].r_pf),
                                            dist_body, pin_transform(m.distal_frames[k].r_bm));
  }

  // Platform on chain 1, pin about S_1 (s_1 in the platform frame).
  const Matrix3d r_dist1_0 = frame(p0.col(0), s0.col(0));
  m.platform_frames = pin_frames(r_dist1_0, Matrix3d::Identity(), s_local.col(0));
  // The payload is rigidly fixed to the platform (both in the platform frame, about O): one body
  // with their summed mass properties, exactly what a Weld gives, without a ninth body in every
  // Simbody pass.
  SimTK::MassProperties platform_mass = mass_properties(p.platform);
  if (p.payload.mass > 0.0) {
    const SimTK::MassProperties payload_mass = mass_properties(p.payload);
    const double mass = platform_mass.getMass() + payload_mass.getMass();
    const SimTK::Vec3 com = (platform_mass.getMass() * platform_mass.getMassCenter() +
                             payload_mass.getMass() * payload_mass.getMassCenter()) / mass;
    platform_mass = SimTK::MassProperties(mass, com, platform_mass.getInertia() + payload_mass.getInertia());
  }
  SimTK::Body::Rigid platform_body(platform_mass);
  m.platform = SimTK::MobilizedBody::Pin(m.distal[0], pin_transform(m.platform_frames.r_pf),
                                         platform_body, pin_transform(m.platform_frames.r_bm));

  // Loop closure of chains 2 and 3: platform s_i perpendicular to distal_i's x (P_i) and z
  // (P_i x S_i) axes.
  for (int i = 1; i < 3; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const SimTK::UnitVec3 s_i(to_simtk(Vector3d(s_local.col(i))));
    m.loops[2 * (k - 1)] = SimTK::Constraint::ConstantAngle(m.platform, s_i, m.distal[k], SimTK::UnitVec3(1, 0, 0));
    m.loops[2 * (k - 1) + 1] =
        SimTK::Constraint::ConstantAngle(m.platform, s_i, m.distal[k], SimTK::UnitVec3(0, 0, 1));
  }

  if (options.gravity) {
    SimTK::Force::UniformGravity(m.forces, m.matter, to_simtk(p.gravity));
    m.gravity = to_simtk(p.gravity);
  }
  m.friction = options.friction;
  m.efficiency = efficiency;
  const std::array<SimTK::MobilizedBody, 7> bodies = {m.proximal[0], m.proximal[1], m.proximal[2], m.distal[0],
                                                      m.distal[1],   m.distal[2],   m.platform};
  for (std::size_t b = 0; b < bodies.size(); ++b) {
    const SimTK::MassProperties& mp = bodies[b].getDefaultMassProperties();
    if (mp.getMass() > 0.0) m.gravity_bodies.push_back({bodies[b], b, mp.getMass(), mp.getMassCenter()});
  }
  SimTK::Force::Custom(m.forces,
                       new GearAndFriction(proximal_handles, m.motor_torques, options.friction, ratio, efficiency));

  m.s_local = s_local;
  m.system.realizeTopology();
  m.default_state = m.system.getDefaultState();
  set_pose(Vector3d::Zero(), Vector3d::Zero());
}

Mechanism::~Mechanism() = default;

void Mechanism::set_pose(const Vector3d& q, const Vector3d& qdot) {
  Impl& m = *impl_;
  const ChainPose c = chain_pose(q, qdot);
  SimTK::State s = m.default_state;
  s.updTime() = 0.0;
  for (std::size_t k = 0; k < 3; ++k) {
    // The proximal pin angle is theta_i by construction (0 at home, about the signed N_i).
    m.proximal[k].setOneQ(s, 0, c.theta(static_cast<int>(k)));
    m.distal[k].setOneQ(s, 0, pin_angle(m.distal_frames[k], c.proximal[k], c.distal[k]));
    m.proximal[k].setOneU(s, 0, c.rates[k](0));
    m.distal[k].setOneU(s, 0, c.rates[k](1));
  }
  m.platform.setOneQ(s, 0, pin_angle(m.platform_frames, c.distal[0], c.platform));
  m.platform.setOneU(s, 0, c.rates[0](2));
  for (int i = 0; i < 3; ++i)
    m.motor_torques.setOneMobilityForce(s, m.proximal[static_cast<std::size_t>(i)], SimTK::MobilizerUIndex(0), 0.0);
  // Project only what violates the constraints: the closed-form pose is normally exact already,
  // and a needless Newton step only adds rounding residue.
  const double tol = m.options.constraint_tolerance;
  m.system.realize(s, SimTK::Stage::Position);
  if (s.getNQErr() > 0 && s.getQErr().normInf() > tol) m.system.projectQ(s, tol);
  m.system.realize(s, SimTK::Stage::Velocity);
  if (s.getNUErr() > 0 && s.getUErr().normInf() > tol) m.system.projectU(s, tol);

  m.applied.setZero();
  if (m.fixed_step()) {
    m.state = s;
    if (m.schur() || m.reduced()) {
      m.tree = s;
      for (const SimTK::Constraint& c : m.loops) c.disable(m.tree);
      m.system.realize(m.tree, SimTK::Stage::Instance);
      m.mv_in = m.mv_out = s.getU();
      for (std::size_t k = 0; k < 3; ++k) {
        m.pin_u[k] = m.proximal[k].getFirstUIndex(m.tree);
        m.pin_u[3 + k] = m.distal[k].getFirstUIndex(m.tree);
      }
      m.pin_u[6] = m.platform.getFirstUIndex(m.tree);
      m.mob_forces = m.s0_u = m.residual = m.s_col = m.m_s_col = s.getU();
      m.settled_valid = false;
      for (const SimTK::Vector* v : {&m.mob_forces, &m.s0_u, &m.residual, &m.s_col, &m.m_s_col})
        if (!v->hasContiguousData()) throw std::logic_error("mechanism: Simbody scratch vector is not contiguous");
      m.body_forces.resize(m.matter.getNumBodies());
      for (std::size_t k = 0; k < 3; ++k) m.u_motor[k] = m.proximal[k].getFirstUIndex(m.tree);
      for (std::size_t k = 0; k < 4; ++k) {
        const SimTK::MobilizedBody& b = k < 3 ? SimTK::MobilizedBody(m.distal[k]) : SimTK::MobilizedBody(m.platform);
        m.u_passive[k] = b.getFirstUIndex(m.tree);
        m.q_passive[k] = b.getFirstQIndex(m.tree);
      }
      // rkn4_reduced integrates q'' = f with qdot = u: seven pins, q and u laid out alike.
      bool pins = m.tree.getNQ() == 7 && m.tree.getNU() == 7;
      for (SimTK::MobilizedBodyIndex b(1); b < m.matter.getNumBodies(); ++b)
        pins = pins && m.matter.getMobilizedBody(b).getFirstQIndex(m.tree) ==
                           m.matter.getMobilizedBody(b).getFirstUIndex(m.tree);
      if (!pins) throw std::logic_error("mechanism: the reduced integrator needs seven pins with q = u layout");
      m.system.realize(m.tree, SimTK::Stage::Velocity);
    }
    m.q0 = m.qsum = m.kq = s.getQ();
    m.u0 = m.usum = m.ku = s.getU();
    m.system.realize(m.state, SimTK::Stage::Acceleration);
    ++m.evaluations;
    for (std::size_t i = 0; i < 3; ++i)
      m.last_stage_theta_ddot(static_cast<int>(i)) = m.proximal[i].getOneUDot(m.state, 0);
    return;
  }
  if (m.options.integrator == MechanismIntegrator::merson) {
    m.integrator = std::make_unique<SimTK::RungeKuttaMersonIntegrator>(m.system);
    m.integrator->setAccuracy(m.options.accuracy);
  } else {
    m.integrator = std::make_unique<SimTK::RungeKutta3Integrator>(m.system);
    m.integrator->setFixedStepSize(m.options.max_step);
  }
  m.integrator->setConstraintTolerance(m.options.constraint_tolerance);
  m.integrator->setAllowInterpolation(false);
  m.integrator->initialize(s);
}

void Mechanism::set_gear_torques(SimTK::State& s, const Vector3d& motor_torques) const {
  const Impl& m = *impl_;
  for (std::size_t i = 0; i < 3; ++i)
    m.motor_torques.setOneMobilityForce(s, m.proximal[i], SimTK::MobilizerUIndex(0),
                                        m.ratio[i] * motor_torques(static_cast<int>(i)));
}

void Mechanism::step(double dt, const Vector3d& motor_torques) {
  Impl& m = *impl_;
  if (m.fixed_step()) {
    if (motor_torques != m.applied) {
      // rkn4_reduced applies them itself (reduced_accelerations); `state` keeps them for
      // constrained queries.
      set_gear_torques(m.state, motor_torques);
      if (m.schur()) set_gear_torques(m.tree, motor_torques);
      m.applied = motor_torques;
    }
    const double n = std::max(1.0, std::ceil(dt / m.options.max_step - 1e-9));
    for (int k = 0; k < static_cast<int>(n); ++k) m.fixed_step_to(dt / n);
    return;
  }
  SimTK::Integrator& integ = *m.integrator;
  if (motor_torques != m.applied) {
    // A discontinuous input: the integrator must restart from the advanced state with it.
    set_gear_torques(integ.updAdvancedState(), motor_torques);
    integ.reinitialize(SimTK::Stage::Dynamics, false);
    m.applied = motor_torques;
  }
  const double t_end = integ.getTime() + dt;
  // The first call after reinitialize() only reports the start of the continuous interval.
  while (integ.getTime() < t_end) integ.stepTo(t_end);
}

Vector3d Mechanism::accelerations(const Vector3d& motor_torques) const {
  Impl& m = *impl_;
  SimTK::State s = m.reduced() ? m.constrained() : m.current();
  set_gear_torques(s, motor_torques);
  m.system.realize(s, SimTK::Stage::Acceleration);
  Vector3d a;
  for (int i = 0; i < 3; ++i) a(i) = m.proximal[static_cast<std::size_t>(i)].getOneUDot(s, 0);
  return a;
}

double Mechanism::time() const { return impl_->current().getTime(); }

Vector3d Mechanism::theta() const {
  const SimTK::State& s = impl_->current();
  Vector3d t;
  for (int i = 0; i < 3; ++i) t(i) = impl_->proximal[static_cast<std::size_t>(i)].getOneQ(s, 0);
  return t;
}

Vector3d Mechanism::theta_dot() const {
  const SimTK::State& s = impl_->current();
  Vector3d t;
  for (int i = 0; i < 3; ++i) t(i) = impl_->proximal[static_cast<std::size_t>(i)].getOneU(s, 0);
  return t;
}

Vector3d Mechanism::theta_ddot() const {
  const SimTK::State& s = impl_->reduced() ? impl_->constrained() : impl_->current();
  impl_->system.realize(s, SimTK::Stage::Acceleration);
  Vector3d t;
  for (int i = 0; i < 3; ++i) t(i) = impl_->proximal[static_cast<std::size_t>(i)].getOneUDot(s, 0);
  return t;
}

Matrix3d Mechanism::platform_rotation() const {
  return to_eigen(impl_->platform.getBodyRotation(impl_->current()).asMat33());
}

Vector3d Mechanism::q() const { return euler_angles(platform_rotation()); }

double Mechanism::loop_closure_error() const {
  const Impl& m = *impl_;
  const SimTK::State& s = m.current();
  const Matrix3d r = platform_rotation();
  const Matrix3d s_local = mechanism_axes().s_local;
  double worst = 0.0;
  for (int i = 0; i < 3; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const Matrix3d r_dist = to_eigen(m.distal[k].getBodyRotation(s).asMat33());
    const Vector3d s_platform = r * s_local.col(i);
    // Distal frame [P_i, S_i, P_i x S_i]: column 1 is the distal's own S_i axis.
    const double misalignment = std::atan2(s_platform.cross(r_dist.col(1)).norm(), s_platform.dot(r_dist.col(1)));
    const Matrix3d r_prox = to_eigen(m.proximal[k].getBodyRotation(s).asMat33());
    const double eq6 = std::asin(std::min(1.0, std::abs(r_prox.col(1).dot(s_platform))));
    worst = std::max({worst, misalignment, eq6});
  }
  return worst;
}

MechanismEnergy Mechanism::energy() const {
  const SimTK::State& s = impl_->current();
  impl_->system.realize(s, SimTK::Stage::Dynamics);
  return MechanismEnergy{impl_->system.calcKineticEnergy(s), impl_->system.calcPotentialEnergy(s)};
}

long Mechanism::integrator_steps() const {
  return impl_->fixed_step() ? impl_->steps : impl_->integrator->getNumStepsTaken();
}

long Mechanism::evaluations() const {
  return impl_->fixed_step() ? impl_->evaluations : impl_->integrator->getNumRealizations();
}

long Mechanism::projections() const {
  return impl_->fixed_step() ? impl_->projections : impl_->integrator->getNumQProjections();
}

Vector3d Mechanism::predicted_theta_ddot() const {
  return impl_->fixed_step() ? impl_->last_stage_theta_ddot : theta_ddot();
}

}  // namespace hip::sim
