// sim/plant/mechanism_integrators.cpp: the fixed-step integrators of the mechanism
// (MechanismIntegrator, mechanism.hpp) on the Simbody system that mechanism.cpp builds: the
// constrained RK4 stages and the default rkn4_reduced (the reduced 3x3 dynamics in the motor
// coordinates, Runge-Kutta-Nystrom), with the loop closures written out and the projection back
// onto them.
//
// Integrator choice (MechanismIntegrator; bench_plant prints them side by side, and callgrind on
// `bench_plant S default` counts the instructions per simulated ms repeatably): rkn4_reduced, the
// default, costs the fewest instructions per ms at the accuracy the tests ask for. Why:
//     - each evaluation realizes the tree (loops disabled) only to Stage::Velocity and takes
//       Simbody's O(n) operators: one inverse dynamics (calcResidualForceIgnoringConstraints) and
//       three M v products (multiplyByM) for the 3x3 reduced mass matrix in the motor coordinates
//       (reduced_accelerations); no realize(Dynamics/Acceleration), no force subsystem, no
//       M^-1 columns and no Schur solve of the loops' multipliers per stage;
//     - the Runge-Kutta-Nystrom form of RK4 (same order, 4 evaluations) puts its 2nd and 3rd
//       evaluation at the same positions, so the 3rd realizes only velocities and reuses S and
//       the reduced mass matrix: three position realizations per step instead of four;
//     - one State: the step's end state, realized once, is both the closure check and the next
//       step's first evaluation; the closures are corrected on the passive pins only when a loop
//       is off by more than the tolerance (see settle_on_loops);
//     - the payload is merged into the platform body (one body fewer in every Simbody pass).
//     Accuracy: tests/plant (energy drift, loop closure, released from rest against the exact
//     reference, open loop along eq. 36, statics, multirate against every step).
//     Not taken: Ralston's 3-stage RK3 on the same evaluation is cheaper but fails the multirate
//     test and needs a loop correction at nearly every step; Baumgarte stabilisation of the
//     closures makes corrections more frequent, not less; calcM instead of three multiplyByM costs
//     more; Heun (RK2) fails the multirate test. What is left is mostly Simbody's
//     realize(Position, Velocity) of the tree (Debian's build: non-inlined SimTK small-matrix code
//     and a dynamic_cast per cache access).
//   rk4: own RK4 with Simbody's constrained realize(Acceleration) per stage; simbody_rk3_fixed and
//     merson: Simbody's own integrators. Slower, kept as independent references (tests/plant).
// Why Simbody's constrained evaluation is slow (callgrind): ~60 % of its realize(Acceleration) is
// calcGMInvGt, which forms G M^-1 G^T column by column through the generic constraint operators
// (multiplyByPVA, a dynamic_cast and a cache lookup per constrained-body access); Debian's Simbody
// is built without NDEBUG, so its debug bookkeeping runs too. The closures' G and bias (two
// ConstantAngle per loop) are written out in closures(); Simbody's own ConstantAngle constraints
// stay in the system for set_pose's projection and the constrained queries (accelerations(),
// theta_ddot()), so the tree evaluation is checked against them (tests/plant, statics).
// Compiled as C++17 without NDEBUG, like every file that includes <Simbody.h>
// (sim/plant/CMakeLists.txt).
#include <Simbody.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "sim/plant/gear_force.hpp"
#include "sim/plant/mechanism_impl.hpp"

namespace hip::sim {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using namespace geometry;

void Mechanism::Impl::stage(double t, double c, double w) {
  SimTK::State& e = state;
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
  for (int i = 0; i < u.size(); ++i) usum[i] += w * ku[i];
  for (std::size_t i = 0; i < 3; ++i)
    last_stage_theta_ddot(static_cast<int>(i)) = ku[proximal[i].getFirstUIndex(e)];
}

// The loop closures on the tree's accelerations ku (in place): all bodies turn about O, pin k
// about its ground axis h_k, so body b turns at w_b = J_b u (J_b: the h_k of b and its
// ancestors) and accelerates at J_b udot + sum (w_parent(k) x h_k) u_k. A closure keeps the
// platform axis a perpendicular to the distal axis d: a.d = 0, whose second derivative is
//   G udot + bias = 0,  G = (a x d)^T (J_p - J_d),
//   bias = (a x d).(sum_p - sum_d of (w_parent x h) u) + (w_p - w_d).((w_p x a) x d + a x (w_d x
//   d)).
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
    const SimTK::MobilizedBody& body =
        b < 3 ? SimTK::MobilizedBody(proximal[b])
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
                                             pin(3, distal_frames[0], w_p0),
                                             pin(6, platform_frames, w_d0)};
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

// The constrained accelerations at `tree` (realized to Velocity) into ku, in the motor
// coordinates: u = S thetadot + s0 with S, s0 from the closures (passive rates
// u_p = -G_p^-1 G_m u_m, G_p the closures' 4x4 block on the passive pins, regular away from the
// mechanism's singular poses), so G udot + bias = 0 for every thetaddot, and
//   (S^T M S) thetaddot = -S^T (M s0 + c(q, u) - f),
// whose right side is Simbody's inverse dynamics at udot = s0 (one call) and whose 3x3 matrix
// takes three products M S e_k (multiplyByM). No Simbody force evaluation: the applied f is
// gravity at each body's centre of mass (the same field as the system's Force::UniformGravity) and
// the gear and friction torques of GearAndFriction and the stops' contact (pin_stop.hpp) on the
// motor pins.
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
    f[u_motor[i]] =
        ideal + gear_loss_and_friction(ideal, omega_motor, friction[i], ratio[i], efficiency[i]);
    if (stops.enabled)
      f[u_motor[i]] += stop_torque(stops, i, proximal[i].getOneQ(e, SimTK::MobilizerQIndex(0)),
                                   e.getU()[u_motor[i]]);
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
// RK4 leaves G u at a few 1e-10 rad/s after each step, so a 1e-9 rad/s bound would correct the
// rates (one more realization) at nearly every step for nothing the positions would show.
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
  // Classical RK4: each stage's offset is a multiple of the previous stage's derivative.
  stage(t0, 0.0, h / 6.0);
  stage(t0 + 0.5 * h, 0.5 * h, h / 3.0);
  stage(t0 + 0.5 * h, 0.5 * h, h / 3.0);
  stage(t0 + h, h, h / 6.0);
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

}  // namespace hip::sim
