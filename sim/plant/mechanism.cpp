// sim/plant/mechanism.cpp: builds and integrates the Simbody model described in mechanism.hpp.
// Geometry (axes at the home pose, signs) comes from firmware/model/kinematics.hpp through
// chain_pose.hpp, so that plant and controller agree on conventions; nothing of firmware/model's
// dynamics is used here. Compiled as C++17: Simbody 3.7's headers are not C++20-clean (see
// chain_pose.hpp and sim/plant/CMakeLists.txt).
//
// Integrator choice (MechanismIntegrator; bench_plant prints them side by side, CPU time, plant at
// 0.1 ms exchange steps under current demands stepped at 1 ms, on a 2-core machine shared by ~8
// builds, so absolute figures are 2-3x pessimistic; ratios from one run, 1 s simulated):
//   Simbody RK-Merson 1e-6, every 1 ms (the first plant): 5.4 evaluations per ms at 50-55 us,
//     3.3-3.7x real time (plus a reinitialize() at every torque change and one more evaluation for
//     the prediction);
//   Simbody RK3, fixed 1 ms: 3 evaluations per ms plus its reinitialize(), 2.5-4.9x;
//   own Heun (RK2), fixed 1 ms: 2 evaluations + 1 projection per ms, 7.9x, but it fails the
//     multirate test (4.3e-4 rad vs 1e-4 against every-step integration, 5 counts) and leaves the
//     open-loop tracking at 5.6e-4 of its 1e-3 rad;
//   own RK4, fixed 1 ms, Simbody's constrained realize(Acceleration) per stage: 4 evaluations per
//     ms at 45-49 us, 5.1-5.6x;
//   own RK4, fixed 1 ms, each stage Simbody's tree dynamics plus the loops' 4x4 Schur complement
//     (rk4_tree_schur, the default): 4 evaluations per ms at 24-28 us, 8.8-9.1x with projection
//     above 1e-11 rad, 10.5-12x above 1e-9 (PlantOptions' default: 0.14-0.4 projections per ms
//     instead of 0.83), 2.7-2.9x the RK-Merson plant;
//   rk4_tree_schur with 2 ms intervals: 17-18x, but it averages the drives' 1 ms torque steps over
//     2 ms, so it is an option (PlantOptions::mechanics_interval, max_step), not the default.
// Why the constrained evaluation is slow (callgrind): ~60 % of Simbody's realize(Acceleration) is
// calcGMInvGt, which forms G M^-1 G^T column by column through the generic constraint operators
// (multiplyByPVA, with a dynamic_cast and a cache lookup per constrained-body access); Debian's
// Simbody is built without NDEBUG, so its debug bookkeeping runs too. The tree evaluation skips
// all of it; the closures' G and bias (two ConstantAngle per loop, written out in
// add_loop_accelerations) cost 4 multiplyByMInv and a 4x4 Cholesky. Topology and model stages are
// realized once; stages write into one State in place (no State copies, no allocation of ours per
// step); the last stage's acceleration serves the plant's in-interval prediction (no extra
// evaluation); Simbody's own constraints still project the loops at each step's end (projectQ,
// projectU, only when off by more than the constraint tolerance) and measure loop closure.
// Accuracy of the default, all at the tests' tolerances with wide margins: passive energy drift
// 5e-15 relative over 10 s, loops 7e-15 rad; released from rest 1e-11 rad from the exact
// reference over 0.5 s; open loop along eq. 36 2.0e-4 rad over 1 s; statics 2e-15 relative;
// multirate vs every step 3.1e-5 rad, 1 count. The issue's ~30x for the plant alone is not reached
// on this loaded machine (10.5-12x measured, perhaps 25-35x unloaded); what is left per evaluation is
// Simbody's generic realize(Position .. Acceleration) of the tree and its allocations.
#include "sim/plant/mechanism.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>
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
      double t = -ratio_[i] / efficiency_[i] * friction_torque(friction_[i], omega_motor);
      if (efficiency_[i] != 1.0) {
        const double ideal = gear_torques_.getOneMobilityForce(s, proximal_[i], SimTK::MobilizerUIndex(0));
        const double sign = ideal > 0.0 ? 1.0 : (ideal < 0.0 ? -1.0 : 0.0);
        const double flow = sign * std::tanh(omega_motor / friction_[i].smoothing_speed);
        t += ideal * (std::pow(efficiency_[i], flow) - 1.0);
      }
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

  bool fixed_step() const {
    return options.integrator == MechanismIntegrator::rk4 || options.integrator == MechanismIntegrator::heun ||
           options.integrator == MechanismIntegrator::rk4_tree_schur;
  }
  bool schur() const { return options.integrator == MechanismIntegrator::rk4_tree_schur; }
  const SimTK::State& current() const { return fixed_step() ? state : integrator->getState(); }
  // One constrained forward-dynamics evaluation at (t, q0 + c kq, u0 + c ku) (c = 0: at q0, u0):
  // leaves qdot, udot in kq, ku and adds w times them to qsum, usum.
  void stage(double t, double c, double w);
  void add_loop_accelerations();
  double u0_stage(int j) const { return tree.getU()[j]; }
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
void Mechanism::Impl::add_loop_accelerations() {
  const SimTK::State& e = tree;
  struct Pin {
    Vector3d h, w_parent;
    int u;
  };
  const auto vec = [](const SimTK::Vec3& v) { return Vector3d(v[0], v[1], v[2]); };
  const auto pin = [&](const SimTK::MobilizedBody& b, const PinFrames& f, const Vector3d& w_parent) {
    return Pin{to_eigen(b.getBodyRotation(e).asMat33()) * f.r_bm.col(2), w_parent, b.getFirstUIndex(e)};
  };
  const Vector3d w_p0 = vec(proximal[0].getBodyAngularVelocity(e));
  const Vector3d w_d0 = vec(distal[0].getBodyAngularVelocity(e));
  const Vector3d w_p = vec(platform.getBodyAngularVelocity(e));
  const Matrix3d r_p = to_eigen(platform.getBodyRotation(e).asMat33());
  const std::array<Pin, 3> platform_chain = {pin(proximal[0], proximal_frames[0], Vector3d::Zero()),
                                             pin(distal[0], distal_frames[0], w_p0),
                                             pin(platform, platform_frames, w_d0)};
  Eigen::Matrix<double, 4, 7> g = Eigen::Matrix<double, 4, 7>::Zero();
  Eigen::Vector4d bias;
  int row = 0;
  for (std::size_t i = 1; i < 3; ++i) {
    const Vector3d w_prox = vec(proximal[i].getBodyAngularVelocity(e));
    const Vector3d w_d = vec(distal[i].getBodyAngularVelocity(e));
    const Matrix3d r_d = to_eigen(distal[i].getBodyRotation(e).asMat33());
    const std::array<Pin, 2> distal_chain = {pin(proximal[i], proximal_frames[i], Vector3d::Zero()),
                                             pin(distal[i], distal_frames[i], w_prox)};
    const Vector3d a = r_p * s_local.col(static_cast<int>(i));
    for (int axis : {0, 2}) {
      const Vector3d d = r_d.col(axis);
      const Vector3d n = a.cross(d);
      double b = (w_p - w_d).dot((w_p.cross(a)).cross(d) + a.cross(w_d.cross(d)));
      for (const Pin& k : platform_chain) {
        g(row, k.u) += n.dot(k.h);
        b += n.dot(k.w_parent.cross(k.h)) * u0_stage(k.u);
      }
      for (const Pin& k : distal_chain) {
        g(row, k.u) -= n.dot(k.h);
        b -= n.dot(k.w_parent.cross(k.h)) * u0_stage(k.u);
      }
      bias(row) = b;
      ++row;
    }
  }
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

// One fixed step of length h from the (projected) state, then the loops projected back onto
// their manifold: Simbody's projectQ/projectU, only where the error exceeds the tolerance.
void Mechanism::Impl::fixed_step_to(double h) {
  const double t0 = state.getTime();
  q0 = state.getQ();  // same sizes: element copies, no allocation
  u0 = state.getU();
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
  state.updTime() = t0 + h;
  SimTK::Vector& q = state.updQ();
  for (int i = 0; i < q.size(); ++i) q[i] = q0[i] + qsum[i];
  SimTK::Vector& u = state.updU();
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
  SimTK::Body::Rigid platform_body(mass_properties(p.platform));
  m.platform = SimTK::MobilizedBody::Pin(m.distal[0], pin_transform(m.platform_frames.r_pf),
                                         platform_body, pin_transform(m.platform_frames.r_bm));
  if (p.payload.mass > 0.0) {
    SimTK::Body::Rigid payload_body(mass_properties(p.payload));
    SimTK::MobilizedBody::Weld(m.platform, SimTK::Transform(), payload_body, SimTK::Transform());
  }

  // Loop closure of chains 2 and 3: platform s_i perpendicular to distal_i's x (P_i) and z
  // (P_i x S_i) axes.
  for (int i = 1; i < 3; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const SimTK::UnitVec3 s_i(to_simtk(Vector3d(s_local.col(i))));
    m.loops[2 * (k - 1)] = SimTK::Constraint::ConstantAngle(m.platform, s_i, m.distal[k], SimTK::UnitVec3(1, 0, 0));
    m.loops[2 * (k - 1) + 1] =
        SimTK::Constraint::ConstantAngle(m.platform, s_i, m.distal[k], SimTK::UnitVec3(0, 0, 1));
  }

  if (options.gravity) SimTK::Force::UniformGravity(m.forces, m.matter, to_simtk(p.gravity));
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
    if (m.schur()) {
      m.tree = s;
      for (const SimTK::Constraint& c : m.loops) c.disable(m.tree);
      m.system.realize(m.tree, SimTK::Stage::Instance);
      m.mv_in = m.mv_out = s.getU();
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
  const Impl& m = *impl_;
  SimTK::State s = m.current();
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
  const SimTK::State& s = impl_->current();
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
