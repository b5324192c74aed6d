// tests/identify/test_identify.cpp: the identification library (sim/identify) on the model
// alone: the regressor equals the model, the base parameters reproduce every parameter set's
// torques, the fit recovers a parameter set from its own exact torques, the recording filter
// differentiates exactly what it should, and the excitation keeps its limits.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "firmware/model/default_parameters.hpp"
#include "firmware/model/inverse_dynamics.hpp"
#include "firmware/model/mass_properties.hpp"
#include "firmware/model/params_toml.hpp"
#include "sim/identify/base_parameters.hpp"
#include "sim/identify/excitation.hpp"
#include "sim/identify/fit.hpp"
#include "sim/identify/recording.hpp"
#include "sim/identify/regressor.hpp"

namespace {

using namespace hip::identify;
using hip::model::Parameters;

// A parameter set unlike the defaults: every body's mass, inertia and centre of mass changed,
// friction and gear changed, a payload.
Parameters<double> odd_parameters(std::uint64_t seed, bool gear) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> f(0.7, 1.3), shift(-0.01, 0.01);
  Parameters<double> p = gear ? hip::model::leg_payload_parameters<double>()
                              : hip::model::default_parameters<double>();
  auto perturb = [&](hip::model::RigidBody<double>& b) {
    hip::model::scale_mass(b, f(rng));
    b.com += Vec3d(shift(rng), shift(rng), shift(rng));
  };
  for (auto& b : p.proximal) perturb(b);
  for (auto& b : p.distal) perturb(b);
  perturb(p.platform);
  for (auto& d : p.drive) {
    d.viscous = 1e-4 * f(rng);
    d.coulomb *= 2 * f(rng);
    d.rotor_inertia *= f(rng);
  }
  return p;
}

struct State {
  Vec3d q, qd, qdd;
};

std::vector<State> random_states(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> pose(-0.5, 0.5), rate(-1.5, 1.5), acc(-6, 6);
  std::vector<State> out;
  while (static_cast<int>(out.size()) < n) {
    State s{Vec3d(pose(rng), pose(rng), pose(rng)), Vec3d(rate(rng), rate(rng), rate(rng)),
            Vec3d(acc(rng), acc(rng), acc(rng))};
    if (hip::model::singularity_margin(s.q) > 0.2) out.push_back(s);
  }
  return out;
}

TEST(IdentifyRegressor, EqualsTheModelsMotorTorqueForAnyParameterSet) {
  for (const bool gear : {false, true}) {
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
      const Parameters<double> p = odd_parameters(seed, gear);
      const ParamVector phi = parameter_vector(p);
      const KnownConstants k = known_constants(p);
      for (const State& s : random_states(25, seed + 10)) {
        const auto id = hip::model::inverse_dynamics(p, s.q, s.qd, s.qdd);
        ASSERT_EQ(id.status, hip::model::KinStatus::kOk);
        const MotorState x{id.theta, id.thetadot, id.thetaddot, s.q};
        std::array<bool, 3> motoring{};
        for (int i = 0; i < 3; ++i)
          motoring[static_cast<std::size_t>(i)] = id.tau_link(i) * id.thetadot(i) >= 0;
        const Vec3d tau = regressor(x, k, motoring) * phi;
        EXPECT_LT((tau - id.tau_motor).norm(), 1e-13 * (1 + id.tau_motor.norm()))
            << "gear " << gear << " seed " << seed;
      }
    }
  }
}

TEST(IdentifyRegressor, PoseOfTheAnglesIsTheForwardKinematics) {
  for (const State& s : random_states(20, 3)) {
    const auto id =
        hip::model::inverse_dynamics(hip::model::default_parameters<double>(), s.q, s.qd, s.qdd);
    Vec3d q;
    ASSERT_TRUE(pose_of(id.theta, Vec3d::Zero(), q));
    EXPECT_LT((q - s.q).norm(), 1e-12);
  }
}

TEST(IdentifyBaseParameters, ReproduceEveryParameterSetsTorques) {
  const Parameters<double> nominal = hip::model::default_parameters<double>();
  const BaseParameters b = find_base_parameters(nominal);
  // A 1:1 drive makes the link's axial inertia and the rotor's one column; the proximal first
  // moment along the motor axis never appears: fewer than kParameterCount.
  EXPECT_LT(b.rank, kParameterCount);
  EXPECT_GT(b.rank, 30);
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const Parameters<double> p = odd_parameters(seed, false);
    const ParamVector phi = parameter_vector(p);
    const Eigen::VectorXd beta = b.beta_of(phi);
    for (const State& s : random_states(20, seed + 30)) {
      const auto id = hip::model::inverse_dynamics(p, s.q, s.qd, s.qdd);
      const MotorState x{id.theta, id.thetadot, id.thetaddot, s.q};
      const Eigen::MatrixXd y = regressor(x, b.known, {true, true, true});
      const Vec3d tau = base_columns(b, y) * beta;
      EXPECT_LT((tau - id.tau_motor).norm(), 1e-10 * (1 + id.tau_motor.norm()));
    }
  }
}

TEST(IdentifyFit, RecoversAParameterSetFromItsOwnTorques) {
  const Parameters<double> nominal = hip::model::default_parameters<double>();
  const Parameters<double> truth = odd_parameters(7, false);
  const BaseParameters b = find_base_parameters(nominal);
  std::vector<Sample> samples;
  for (const State& s : random_states(400, 99)) {
    const auto id = hip::model::inverse_dynamics(truth, s.q, s.qd, s.qdd);
    samples.push_back(
        Sample{0.0, MotorState{id.theta, id.thetadot, id.thetaddot, s.q}, id.tau_motor});
  }
  const FitResult f =
      fit_parameters(b, samples, nominal, FitOptions{0.0, 0.0});  // states, not a series
  const Eigen::VectorXd beta_true = b.beta_of(parameter_vector(truth));
  // Exact torques: only the prior towards the nominal model (fit.hpp) and the consistency
  // projections keep the fit off the truth (measured 9.1e-6 on |beta| = 3.3e-2).
  EXPECT_LT((f.beta - beta_true).norm(), 1.5e-5);
  EXPECT_EQ(f.inconsistency, "");
  // The parameter set written out predicts the truth's torques through the model itself, up to
  // that (measured at most 5.7e-6 N m of torques near 0.3 N m).
  for (const State& s : random_states(20, 5)) {
    const auto a = hip::model::inverse_dynamics(truth, s.q, s.qd, s.qdd);
    const auto c = hip::model::inverse_dynamics(f.parameters, s.q, s.qd, s.qdd);
    EXPECT_LT((a.tau_motor - c.tau_motor).norm(), 8e-6);
  }
  // ... and survives the TOML round trip that hip-firmware --config reads.
  const Parameters<double> back =
      hip::model::parse_parameters(hip::model::to_toml(f.parameters), "identified");
  EXPECT_TRUE(hip::model::identical(back, f.parameters));
}

TEST(IdentifyFit, NegativeFrictionIsFixedAtZero) {
  Parameters<double> nominal = hip::model::default_parameters<double>();
  Parameters<double> truth = nominal;
  for (auto& d : truth.drive) d.coulomb = 0;  // noise then pushes some estimates below zero
  const BaseParameters b = find_base_parameters(nominal);
  std::mt19937_64 rng(4);
  std::normal_distribution<double> noise(0, 2e-3);
  std::vector<Sample> samples;
  for (const State& s : random_states(300, 8)) {
    const auto id = hip::model::inverse_dynamics(truth, s.q, s.qd, s.qdd);
    samples.push_back(Sample{0.0, MotorState{id.theta, id.thetadot, id.thetaddot, s.q},
                             id.tau_motor + Vec3d(noise(rng), noise(rng), noise(rng))});
  }
  const FitResult f =
      fit_parameters(b, samples, nominal, FitOptions{0.0, 0.0});  // states, not a series
  for (const auto& d : f.parameters.drive) {
    EXPECT_GE(d.coulomb, 0.0);
    EXPECT_GE(d.viscous, 0.0);
  }
  EXPECT_GT(f.sigma.minCoeff(), 1e-3);
  EXPECT_LT(f.sigma.maxCoeff(), 3e-3);
}

TEST(IdentifyRecording, FilterDifferentiatesACubicExactly) {
  Recording r;
  for (int k = 0; k < 400; ++k) {
    const double t = 1e-3 * k;
    r.t.push_back(t);
    r.theta.push_back(Vec3d(0.1 + 0.2 * t - 0.3 * t * t + 0.4 * t * t * t, -0.1 * t * t, 0.05 * t));
    r.tau.push_back(Vec3d(t, 1, -t));
  }
  const std::vector<Sample> s = prepare_samples(r, FilterOptions{20, 7});
  ASSERT_FALSE(s.empty());
  for (const Sample& x : s) {
    const double t = x.tau(0);  // the filtered time
    EXPECT_NEAR(x.x.thetadot(0), 0.2 - 0.6 * t + 1.2 * t * t, 1e-9);
    EXPECT_NEAR(x.x.thetaddot(0), -0.6 + 2.4 * t, 1e-6);
    EXPECT_NEAR(x.x.thetaddot(1), -0.2, 1e-6);
  }
}

TEST(IdentifyRecording, RefusesAGap) {
  Recording r;
  for (int k = 0; k < 400; ++k) {
    r.t.push_back(1e-3 * k + (k > 200 ? 2e-3 : 0));
    r.theta.push_back(Vec3d::Zero());
    r.tau.push_back(Vec3d::Zero());
  }
  EXPECT_THROW(prepare_samples(r), std::invalid_argument);
}

TEST(IdentifyExcitation, StartsAndEndsAtRestWithinItsLimits) {
  const Parameters<double> nominal = hip::model::default_parameters<double>();
  const BaseParameters b = find_base_parameters(nominal);
  ExcitationSearch s;
  s.candidates = 6;
  s.refinements = 10;
  ExcitationLimits l;
  double cond = 0;
  const Excitation e = optimise_excitation(b, nominal, l, s, cond);
  EXPECT_EQ(check_limits(e, l, nominal), "");
  EXPECT_NEAR(cond, excitation_condition(e, b, nominal), 1e-9 * cond);
  for (const double t : {0.0, e.period}) {
    Vec3d q, qd, qdd;
    e.sample(t, q, qd, qdd);
    EXPECT_LT(q.norm(), 1e-12);
    EXPECT_LT(qd.norm(), 1e-12);
    EXPECT_LT(qdd.norm(), 1e-9);
  }
}

}  // namespace
