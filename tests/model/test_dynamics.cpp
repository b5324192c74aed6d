// tests/model/test_dynamics.cpp: the virtual-work dynamics of dynamics.hpp checked by power
// balance and by an independent Lagrange route (T - V built from numerically differentiated body
// orientations, then the Euler-Lagrange equations by numerical differentiation), on the paper's
// trajectory (eq. 36) with a payload, off-centre masses and full inertia tensors.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "firmware/model/dynamics.hpp"
#include "firmware/model/kinematics.hpp"
#include "model_test_fixtures.hpp"

namespace hip::model {
namespace {

using test::paper_trajectory;
using test::rich_parameters;

struct State {
  Vec3<double> q, theta, thetadot, thetaddot;
};

State paper_state(double t) {
  const test::TrajectorySample s = paper_trajectory(t);
  State st;
  st.q = s.q;
  st.theta = inverse_kinematics(s.q).theta;
  st.thetadot = theta_rate(st.theta, s.q, s.qdot);
  st.thetaddot = theta_accel(st.theta, s.q, s.qdot, s.qddot);
  return st;
}

double energy(const Parameters<double>& p, const State& s) {
  return kinetic_energy(p, s.theta, s.q, s.thetadot) + potential_energy(p, s.theta, s.q);
}

TEST(Dynamics, PowerBalanceAlongPaperTrajectory) {
  const Parameters<double> p = rich_parameters();
  const double h = 1e-5;
  double peak_power = 0.0, worst = 0.0;
  for (double t = 0.0; t <= 8.0; t += 0.01) {
    const State s = paper_state(t);
    const double power = link_torques(p, s.theta, s.q, s.thetadot, s.thetaddot).dot(s.thetadot);
    const double de_dt = (energy(p, paper_state(t + h)) - energy(p, paper_state(t - h))) / (2 * h);
    peak_power = std::max(peak_power, std::abs(power));
    worst = std::max(worst, std::abs(power - de_dt));
  }
  EXPECT_GT(peak_power, 0.1);
  EXPECT_LT(worst, 1e-7 * peak_power);
  std::printf("power balance: worst |tau.thetadot - dE/dt| / peak power = %.3g\n",
              worst / peak_power);
}

// The independent route. Body orientations from the position kinematics only.
std::array<Mat3<double>, kBodyCount> orientations(const Vec3<double>& theta,
                                                  const Vec3<double>& q_guess) {
  const FkResult<double> fk = forward_kinematics(theta, q_guess);
  EXPECT_EQ(fk.status, KinStatus::kOk);
  const Mat3<double> p = intermediate_axes(theta), s = platform_axes(fk.q);
  std::array<Mat3<double>, kBodyCount> r;
  for (int i = 0; i < 3; ++i) {
    const Vec3<double> n = Vec3<double>::Unit(i);  // eq. 2's N_i, the axis of the link's frame
    r[static_cast<std::size_t>(i)] << n, p.col(i), n.cross(p.col(i));
    r[static_cast<std::size_t>(3 + i)] << p.col(i), s.col(i), p.col(i).cross(s.col(i));
  }
  r[kPlatform] = rotation(fk.q);
  r[kPayload] = r[kPlatform];
  return r;
}

struct NumericLagrange {
  const Parameters<double>& p;
  Vec3<double> q_guess;

  // Mass matrix from T = 1/2 sum omega_b^T I_O omega_b with omega_b per unit thetadot_j taken
  // from central differences of R_b: [omega]x = Rdot R^T.
  Mat3<double> mass(const Vec3<double>& theta) const {
    const double e = 1e-5;
    const auto r0 = orientations(theta, q_guess);
    std::array<std::array<Vec3<double>, 3>, kBodyCount> w{};
    for (int j = 0; j < 3; ++j) {
      const Vec3<double> d = Vec3<double>::Unit(j) * e;
      const auto rp = orientations(theta + d, q_guess), rm = orientations(theta - d, q_guess);
      for (std::size_t b = 0; b < kBodyCount; ++b) {
        const Mat3<double> om = (rp[b] - rm[b]) / (2 * e) * r0[b].transpose();
        w[b][static_cast<std::size_t>(j)] = Vec3<double>(om(2, 1), om(0, 2), om(1, 0));
      }
    }
    Mat3<double> m = Mat3<double>::Zero();
    for (std::size_t b = 0; b < kBodyCount; ++b) {
      const RigidBody<double>& rb = body_parameters(p, static_cast<int>(b));
      const Mat3<double> io =
          r0[b] *
          (rb.inertia + rb.mass * (rb.com.squaredNorm() * Mat3<double>::Identity() -
                                   rb.com * rb.com.transpose())) *
          r0[b].transpose();
      for (int j = 0; j < 3; ++j) {
        for (int k = 0; k < 3; ++k) {
          m(j, k) += w[b][static_cast<std::size_t>(j)].dot(io * w[b][static_cast<std::size_t>(k)]);
        }
      }
    }
    return m;
  }

  double potential(const Vec3<double>& theta) const {
    const auto r = orientations(theta, q_guess);
    double v = 0.0;
    for (std::size_t b = 0; b < kBodyCount; ++b) {
      const RigidBody<double>& rb = body_parameters(p, static_cast<int>(b));
      v -= rb.mass * p.gravity.dot(r[b] * rb.com);
    }
    return v;
  }

  // tau = d/dt(M thetadot) - dT/dtheta + dV/dtheta with the theta-derivatives by differences.
  Vec3<double> torque(const Vec3<double>& theta, const Vec3<double>& td,
                      const Vec3<double>& tdd) const {
    const double h = 1e-4, hv = 1e-5;
    std::array<Mat3<double>, 3> dm;
    Vec3<double> dv;
    for (int k = 0; k < 3; ++k) {
      const Vec3<double> d = Vec3<double>::Unit(k) * h;
      dm[static_cast<std::size_t>(k)] = (mass(theta + d) - mass(theta - d)) / (2 * h);
      const Vec3<double> dvv = Vec3<double>::Unit(k) * hv;
      dv(k) = (potential(theta + dvv) - potential(theta - dvv)) / (2 * hv);
    }
    Mat3<double> mdot = Mat3<double>::Zero();
    Vec3<double> dt_dtheta;
    for (int k = 0; k < 3; ++k) {
      mdot += dm[static_cast<std::size_t>(k)] * td(k);
      dt_dtheta(k) = 0.5 * td.dot(dm[static_cast<std::size_t>(k)] * td);
    }
    return mass(theta) * tdd + mdot * td - dt_dtheta + dv;
  }
};

TEST(Dynamics, MatchesLagrangeByNumericalDifferentiation) {
  const Parameters<double> p = rich_parameters();
  double peak = 0.0, worst = 0.0;
  for (double t = 0.0; t <= 8.0; t += 0.25) {
    const State s = paper_state(t);
    const NumericLagrange lag{p, s.q};
    const Vec3<double> ref = lag.torque(s.theta, s.thetadot, s.thetaddot);
    const Vec3<double> tau = link_torques(p, s.theta, s.q, s.thetadot, s.thetaddot);
    peak = std::max(peak, tau.cwiseAbs().maxCoeff());
    worst = std::max(worst, (tau - ref).cwiseAbs().maxCoeff());
    EXPECT_LT((mass_matrix(p, s.theta, s.q) - lag.mass(s.theta)).norm(),
              1e-8 * mass_matrix(p, s.theta, s.q).norm());
  }
  EXPECT_LT(worst, 1e-6 * peak) << "peak " << peak;
  RecordProperty("lagrange_relative_error", std::to_string(worst / peak));
  std::printf("Lagrange route: worst |tau - tau_lagrange| / peak = %.3g (peak %.4g N m)\n",
              worst / peak, peak);
}

TEST(Dynamics, ForwardDynamicsInvertsLinkTorques) {
  const Parameters<double> p = rich_parameters();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 200; ++k) {
    const Vec3<double> q = 0.6 * Vec3<double>(u(rng), u(rng), u(rng));
    const Vec3<double> theta = inverse_kinematics(q).theta;
    const Vec3<double> td = 2.0 * Vec3<double>(u(rng), u(rng), u(rng));
    const Vec3<double> tdd = 5.0 * Vec3<double>(u(rng), u(rng), u(rng));
    const Vec3<double> tau = link_torques(p, theta, q, td, tdd);
    EXPECT_LT((forward_dynamics(p, theta, q, td, tau) - tdd).norm(), 1e-9 * (1 + tdd.norm()));
  }
}

TEST(Dynamics, DecompositionIsConsistent) {
  const Parameters<double> p = rich_parameters();
  const State s = paper_state(1.3);
  const Mat3<double> m = mass_matrix(p, s.theta, s.q);
  EXPECT_LT((m - m.transpose()).norm(), 1e-15 * m.norm());
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Mat3<double>>(m).eigenvalues().minCoeff(), 0.0);
  const Vec3<double> tau = link_torques(p, s.theta, s.q, s.thetadot, s.thetaddot);
  EXPECT_LT((m * s.thetaddot + bias_torques(p, s.theta, s.q, s.thetadot) - tau).norm(), 1e-12);
  EXPECT_LT(
      (gravity_torques(p, s.theta, s.q) -
       link_torques(p, s.theta, s.q, Vec3<double>::Zero().eval(), Vec3<double>::Zero().eval()))
          .norm(),
      1e-14);
  EXPECT_NEAR(kinetic_energy(p, s.theta, s.q, s.thetadot), 0.5 * s.thetadot.dot(m * s.thetadot),
              1e-14);
}

TEST(Dynamics, QSpaceFormUsesJTransposeAndReproducesLinkTorques) {
  const Parameters<double> p = rich_parameters();
  for (double t = 0.0; t <= 8.0; t += 0.5) {
    const test::TrajectorySample ts = paper_trajectory(t);
    const State s = paper_state(t);
    const QSpaceDynamics<double> d = qspace_dynamics(p, s.theta, s.q, ts.qdot);
    const Mat3<double> j = jacobians(s.theta, s.q).J;
    const Vec3<double> f = d.H * ts.qddot + d.C * ts.qdot + d.G;
    const Vec3<double> tau = link_torques(p, s.theta, s.q, s.thetadot, s.thetaddot);
    EXPECT_LT((j.transpose() * f - tau).norm(), 1e-11 * (1 + tau.norm()));
    // The paper's printed tau = J F is not the same thing (J is not symmetric).
    EXPECT_GT((j * f - tau).norm(), 1e-3 * tau.norm());
    EXPECT_LT((d.H - d.H.transpose()).norm(), 1e-12 * d.H.norm());
    // Power is the same in both coordinates.
    EXPECT_NEAR(f.dot(ts.qdot), tau.dot(s.thetadot), 1e-12);
  }
}

TEST(Dynamics, MotorTorquesApplyGearEfficiencyInTheDirectionOfPowerFlow) {
  Parameters<double> p = rich_parameters();
  const State s = paper_state(0.7);
  const Vec3<double> tau = link_torques(p, s.theta, s.q, s.thetadot, s.thetaddot);
  for (Drive<double>& d : p.drive) {
    d.gear_ratio = 1.0;
    d.gear_efficiency = 1.0;
    d.rotor_inertia = 0.0;
    d.viscous = 0.0;
    d.coulomb = 0.0;
  }
  EXPECT_LT((motor_torques(p, s.theta, s.q, s.thetadot, s.thetaddot) - tau).norm(), 1e-15);
  const double n = 26.0, eta = 0.7, jr = 2e-5, bv = 1e-4, fc = 3e-3;
  for (Drive<double>& d : p.drive) {
    d.gear_ratio = n;
    d.gear_efficiency = eta;
    d.rotor_inertia = jr;
    d.viscous = bv;
    d.coulomb = fc;
  }
  const Vec3<double> tm = motor_torques(p, s.theta, s.q, s.thetadot, s.thetaddot);
  int motoring = 0, generating = 0;
  for (int i = 0; i < 3; ++i) {
    const bool drives = tau(i) * s.thetadot(i) >= 0;
    (drives ? motoring : generating)++;
    const double load = drives ? tau(i) / (n * eta) : tau(i) * eta / n;
    const double expect =
        load + jr * n * s.thetaddot(i) + bv * n * s.thetadot(i) + fc * (s.thetadot(i) > 0 ? 1 : -1);
    EXPECT_NEAR(tm(i), expect, 1e-15);
    // The motor's mechanical power covers the link's plus losses when it drives the load.
    if (drives) {
      EXPECT_GE(tm(i) * n * s.thetadot(i), tau(i) * s.thetadot(i));
    }
  }
  EXPECT_GT(motoring + generating, 0);
}

TEST(Dynamics, RotorVariantOfTheMassMatrixAddsReflectedInertia) {
  Parameters<double> p = rich_parameters();
  for (Drive<double>& d : p.drive) d.gear_ratio = 10.0;
  const State s = paper_state(2.0);
  const Mat3<double> diff = mass_matrix_with_rotors(p, s.theta, s.q) - mass_matrix(p, s.theta, s.q);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(diff(i, i), 100.0 * p.drive[static_cast<std::size_t>(i)].rotor_inertia, 1e-15);
  }
  EXPECT_NEAR(diff.norm(), diff.diagonal().norm(), 1e-15);
}

TEST(Dynamics, InverseDynamicsBundleMatchesTheSeparateFunctions) {
  const Parameters<double> p = leg_payload_parameters<double>();
  for (double t = 0.0; t <= 8.0; t += 0.37) {
    const test::TrajectorySample ts = paper_trajectory(t);
    const State s = paper_state(t);
    const InverseDynamics<double> id = inverse_dynamics(p, ts.q, ts.qdot, ts.qddot);
    ASSERT_EQ(id.status, KinStatus::kOk);
    EXPECT_EQ(id.theta, s.theta);
    EXPECT_LT((id.thetadot - s.thetadot).norm(), 1e-15);
    EXPECT_LT((id.thetaddot - s.thetaddot).norm(), 1e-14);
    EXPECT_LT((id.tau_link - link_torques(p, s.theta, s.q, s.thetadot, s.thetaddot)).norm(), 1e-14);
    EXPECT_LT((id.tau_motor - motor_torques(p, s.theta, s.q, s.thetadot, s.thetaddot)).norm(),
              1e-15);
    EXPECT_LT((id.jac.J - jacobians(s.theta, s.q).J).norm(), 1e-15);
  }
  EXPECT_EQ(inverse_dynamics(p, Vec3<double>(0, std::numbers::pi / 2, 0),
                             Vec3<double>::Zero().eval(), Vec3<double>::Zero().eval())
                .status,
            KinStatus::kSingular);
}

TEST(Dynamics, ForwardDynamicsWithRotorsInvertsTheRotorMassMatrix) {
  Parameters<double> p = rich_parameters();
  for (Drive<double>& d : p.drive) d.gear_ratio = 12.0;
  const State s = paper_state(4.2);
  const Vec3<double> tau = mass_matrix_with_rotors(p, s.theta, s.q) * s.thetaddot +
                           bias_torques(p, s.theta, s.q, s.thetadot);
  EXPECT_LT((forward_dynamics_with_rotors(p, s.theta, s.q, s.thetadot, tau) - s.thetaddot).norm(),
            1e-10 * s.thetaddot.norm());
}

TEST(Dynamics, FloatInstantiationAgreesWithDouble) {
  const Parameters<double> pd = default_parameters<double>();
  const Parameters<float> pf = default_parameters<float>();
  const State s = paper_state(3.1);
  const Vec3<double> td = link_torques(pd, s.theta, s.q, s.thetadot, s.thetaddot);
  const Vec3<float> tf =
      link_torques(pf, Vec3<float>(s.theta.cast<float>()), Vec3<float>(s.q.cast<float>()),
                   Vec3<float>(s.thetadot.cast<float>()), Vec3<float>(s.thetaddot.cast<float>()));
  EXPECT_LT((tf.cast<double>() - td).norm(), 1e-5 * td.norm());
}

}  // namespace
}  // namespace hip::model
