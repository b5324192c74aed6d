// sim/plant/mechanism.cpp: builds the Simbody model described in mechanism.hpp (bodies, pins,
// the four loop closures, gravity, the gear and friction force) and answers its queries; the
// integrators are in mechanism_integrators.cpp, the state they share in mechanism_impl.hpp.
// Geometry (axes at the home pose, signs) comes from firmware/model/kinematics.hpp through
// chain_pose.hpp, so that plant and controller agree on conventions; nothing of firmware/model's
// dynamics is used here. Compiled as C++17: Simbody 3.7's headers are not C++20-clean (see
// chain_pose.hpp and sim/plant/CMakeLists.txt).
#include "sim/plant/mechanism.hpp"

#include <Simbody.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "firmware/model/body_frames.hpp"
#include "sim/plant/chain_pose.hpp"
#include "sim/plant/gear_force.hpp"
#include "sim/plant/mechanism_impl.hpp"

namespace hip::sim {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using namespace geometry;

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

    // The link's frame has eq. 2's axis first (body_frames.hpp); the pin turns it about the signed
    // motor axis N_i, which in that frame is -e_x for chain 3.
    const Matrix3d r_prox0 = model::proximal_frame<double>(i, p0.col(i));
    const Vector3d spin_axis = r_prox0.transpose() * n;
    m.proximal_frames[k] = pin_frames(Matrix3d::Identity(), r_prox0, spin_axis);
    SimTK::Body::Rigid prox_body(mass_properties(p.proximal[k], rotor, spin_axis));
    m.proximal[k] = SimTK::MobilizedBody::Pin(ground, pin_transform(m.proximal_frames[k].r_pf),
                                              prox_body, pin_transform(m.proximal_frames[k].r_bm));
    proximal_handles[k] = m.proximal[k];

    const Matrix3d r_dist0 = model::distal_frame<double>(p0.col(i), s0.col(i));
    m.distal_frames[k] = pin_frames(r_prox0, r_dist0, Vector3d::UnitX());
    SimTK::Body::Rigid dist_body(mass_properties(p.distal[k]));
    m.distal[k] = SimTK::MobilizedBody::Pin(m.proximal[k], pin_transform(m.distal_frames[k].r_pf),
                                            dist_body, pin_transform(m.distal_frames[k].r_bm));
  }

  // Platform on chain 1, pin about S_1 (s_1 in the platform frame).
  const Matrix3d r_dist1_0 = model::distal_frame<double>(p0.col(0), s0.col(0));
  m.platform_frames = pin_frames(r_dist1_0, Matrix3d::Identity(), s_local.col(0));
  // The payload is rigidly fixed to the platform (both in the platform frame, about O): one body
  // with their summed mass properties, exactly what a Weld gives, without a ninth body in every
  // Simbody pass.
  SimTK::MassProperties platform_mass = mass_properties(p.platform);
  if (p.payload.mass > 0.0) {
    const SimTK::MassProperties payload_mass = mass_properties(p.payload);
    const double mass = platform_mass.getMass() + payload_mass.getMass();
    const SimTK::Vec3 com = (platform_mass.getMass() * platform_mass.getMassCenter() +
                             payload_mass.getMass() * payload_mass.getMassCenter()) /
                            mass;
    platform_mass =
        SimTK::MassProperties(mass, com, platform_mass.getInertia() + payload_mass.getInertia());
  }
  SimTK::Body::Rigid platform_body(platform_mass);
  m.platform = SimTK::MobilizedBody::Pin(m.distal[0], pin_transform(m.platform_frames.r_pf),
                                         platform_body, pin_transform(m.platform_frames.r_bm));

  // Loop closure of chains 2 and 3: platform s_i perpendicular to distal_i's x (P_i) and z
  // (P_i x S_i) axes.
  for (int i = 1; i < 3; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const SimTK::UnitVec3 s_i(to_simtk(Vector3d(s_local.col(i))));
    m.loops[2 * (k - 1)] =
        SimTK::Constraint::ConstantAngle(m.platform, s_i, m.distal[k], SimTK::UnitVec3(1, 0, 0));
    m.loops[2 * (k - 1) + 1] =
        SimTK::Constraint::ConstantAngle(m.platform, s_i, m.distal[k], SimTK::UnitVec3(0, 0, 1));
  }

  if (options.gravity) {
    SimTK::Force::UniformGravity(m.forces, m.matter, to_simtk(p.gravity));
    m.gravity = to_simtk(p.gravity);
  }
  m.friction = options.friction;
  m.stops = options.stops;
  m.efficiency = efficiency;
  const std::array<SimTK::MobilizedBody, 7> bodies = {m.proximal[0], m.proximal[1], m.proximal[2],
                                                      m.distal[0],   m.distal[1],   m.distal[2],
                                                      m.platform};
  for (std::size_t b = 0; b < bodies.size(); ++b) {
    const SimTK::MassProperties& mp = bodies[b].getDefaultMassProperties();
    if (mp.getMass() > 0.0)
      m.gravity_bodies.push_back({bodies[b], b, mp.getMass(), mp.getMassCenter()});
  }
  SimTK::Force::Custom(
      m.forces, new GearAndFriction(proximal_handles, m.motor_torques, options.friction, ratio,
                                    efficiency, options.stops));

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
    m.motor_torques.setOneMobilityForce(s, m.proximal[static_cast<std::size_t>(i)],
                                        SimTK::MobilizerUIndex(0), 0.0);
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
    if (m.reduced()) {
      m.tree = s;
      for (const SimTK::Constraint& c : m.loops) c.disable(m.tree);
      m.system.realize(m.tree, SimTK::Stage::Instance);
      for (std::size_t k = 0; k < 3; ++k) {
        m.pin_u[k] = m.proximal[k].getFirstUIndex(m.tree);
        m.pin_u[3 + k] = m.distal[k].getFirstUIndex(m.tree);
      }
      m.pin_u[6] = m.platform.getFirstUIndex(m.tree);
      m.mob_forces = m.s0_u = m.residual = m.s_col = m.m_s_col = s.getU();
      m.settled_valid = false;
      for (const SimTK::Vector* v : {&m.mob_forces, &m.s0_u, &m.residual, &m.s_col, &m.m_s_col})
        if (!v->hasContiguousData())
          throw std::logic_error("mechanism: Simbody scratch vector is not contiguous");
      m.body_forces.resize(m.matter.getNumBodies());
      for (std::size_t k = 0; k < 3; ++k) m.u_motor[k] = m.proximal[k].getFirstUIndex(m.tree);
      for (std::size_t k = 0; k < 4; ++k) {
        const SimTK::MobilizedBody& b =
            k < 3 ? SimTK::MobilizedBody(m.distal[k]) : SimTK::MobilizedBody(m.platform);
        m.u_passive[k] = b.getFirstUIndex(m.tree);
        m.q_passive[k] = b.getFirstQIndex(m.tree);
      }
      // rkn4_reduced integrates q'' = f with qdot = u: seven pins, q and u laid out alike.
      bool pins = m.tree.getNQ() == 7 && m.tree.getNU() == 7;
      for (SimTK::MobilizedBodyIndex b(1); b < m.matter.getNumBodies(); ++b)
        pins = pins && m.matter.getMobilizedBody(b).getFirstQIndex(m.tree) ==
                           m.matter.getMobilizedBody(b).getFirstUIndex(m.tree);
      if (!pins)
        throw std::logic_error(
            "mechanism: the reduced integrator needs seven pins with q = u layout");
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
    const double misalignment =
        std::atan2(s_platform.cross(r_dist.col(1)).norm(), s_platform.dot(r_dist.col(1)));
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
