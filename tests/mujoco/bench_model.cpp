// tests/mujoco/bench_model.cpp: timing of firmware/model (inverse kinematics, forward kinematics,
// Jacobians, full inverse dynamics) against MuJoCo's inverse dynamics of the same mechanism, side
// by side in one run. Target: IK + J + inverse dynamics together at least
// 20x faster than the engine and under 2 us. The figures are printed after the table as
//   model_ik_j_id_ns=... engine_closed_loop_ns=... mj_inverse_ns=... ratio_engine_over_model=...
// (CPU time per call, measured in this run). "The engine" is MuJoCo's closed-loop inverse
// dynamics (sim/mujoco/closed_loop_inverse_dynamics.hpp: tree state, mj_rne, projection), the
// computation that gives the same torques; mj_inverse alone on the open tree is printed too.
// States cycle through the paper's trajectory (eq. 36) with the off-centre test parameters.
// "The model" in the ratio is the per-cycle path a controller uses: the fused
// inverse_dynamics(DynamicsModel, q, qdot, qddot) (IK, J, motor rates and accelerations, link
// and motor torques from one evaluation of the trigonometry; DynamicsModel built once from the
// parameters); the separate calls (IK + J + motor_torques) are timed and printed as well.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <numbers>
#include <string>
#include <vector>

#include "firmware/model/body_motion.hpp"
#include "firmware/model/dynamics.hpp"
#include "firmware/model/dynamics_model.hpp"
#include "firmware/model/jacobian.hpp"
#include "firmware/model/kinematics.hpp"
#include "sim/mujoco/closed_loop_inverse_dynamics.hpp"
#include "tests/mujoco/test_parameters.hpp"

namespace {

using Eigen::Vector3d;
using hip::model::Parameters;

struct Sample {
  Vector3d q, qdot, qddot, theta, thetadot, thetaddot;
};

const std::vector<Sample>& samples() {
  static const std::vector<Sample> s = [] {
    constexpr double pi = std::numbers::pi;
    std::vector<Sample> out;
    for (int k = 0; k < 800; ++k) {
      const double t = 0.01 * k;
      Sample x;
      x.q = Vector3d(-std::sin(2 * t + pi) / 2, std::sin(2 * t + pi / 2) / 2,
                     -std::sin(2 * t + pi) / 2);
      x.qdot = Vector3d(-std::cos(2 * t + pi), std::cos(2 * t + pi / 2), -std::cos(2 * t + pi));
      x.qddot = Vector3d(2 * std::sin(2 * t + pi), -2 * std::sin(2 * t + pi / 2),
                         2 * std::sin(2 * t + pi));
      x.theta = hip::model::inverse_kinematics(x.q).theta;
      x.thetadot = hip::model::theta_rate(x.theta, x.q, x.qdot);
      x.thetaddot = hip::model::theta_accel(x.theta, x.q, x.qdot, x.qddot);
      out.push_back(x);
    }
    return out;
  }();
  return s;
}

const Parameters<double>& params() {
  static const Parameters<double> p = hip::test::off_centre_parameters();
  return p;
}

void BM_ModelInverseKinematics(benchmark::State& st) {
  const auto& s = samples();
  std::size_t k = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(hip::model::inverse_kinematics(s[k].q));
    k = (k + 1) % s.size();
  }
}

// Newton from the previous sample's pose (10 ms earlier), as in the control cycle.
void BM_ModelForwardKinematics(benchmark::State& st) {
  const auto& s = samples();
  std::size_t k = 1;
  for (auto _ : st) {
    benchmark::DoNotOptimize(hip::model::forward_kinematics(s[k].theta, s[k - 1].q));
    k = k + 1 < s.size() ? k + 1 : 1;
  }
}

void BM_ModelJacobians(benchmark::State& st) {
  const auto& s = samples();
  std::size_t k = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(hip::model::jacobians(s[k].theta, s[k].q));
    k = (k + 1) % s.size();
  }
}

void BM_ModelMotorTorques(benchmark::State& st) {
  const auto& s = samples();
  const auto& p = params();
  std::size_t k = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(
        hip::model::motor_torques(p, s[k].theta, s[k].q, s[k].thetadot, s[k].thetaddot));
    k = (k + 1) % s.size();
  }
}

// The kinematic half of the dynamics alone (every body's orientation, W_b and alpha0_b), to show
// where motor_torques spends its time.
void BM_ModelBodyMotions(benchmark::State& st) {
  const auto& s = samples();
  std::size_t k = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(hip::model::body_motions(s[k].theta, s[k].q, s[k].thetadot));
    k = (k + 1) % s.size();
  }
}

// The target's sum: IK, J and the full inverse dynamics for one state.
void BM_ModelIkJacobianDynamics(benchmark::State& st) {
  const auto& s = samples();
  const auto& p = params();
  std::size_t k = 0;
  for (auto _ : st) {
    const auto ik = hip::model::inverse_kinematics(s[k].q);
    const auto jac = hip::model::jacobians(ik.theta, s[k].q);
    benchmark::DoNotOptimize(jac);
    benchmark::DoNotOptimize(
        hip::model::motor_torques(p, ik.theta, s[k].q, s[k].thetadot, s[k].thetaddot));
    k = (k + 1) % s.size();
  }
}

// The fused per-cycle path: everything of the line above (and the motor rates and accelerations,
// which the line above takes precomputed) from q, qdot, qddot.
void BM_ModelFusedInverseDynamics(benchmark::State& st) {
  const auto& s = samples();
  const hip::model::DynamicsModel<double> d = hip::model::make_dynamics_model(params());
  std::size_t k = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(hip::model::inverse_dynamics(d, s[k].q, s[k].qdot, s[k].qddot));
    k = (k + 1) % s.size();
  }
}

// The bundled call with Parameters (builds the DynamicsModel on every call).
void BM_ModelInverseDynamicsFromParameters(benchmark::State& st) {
  const auto& s = samples();
  const auto& p = params();
  std::size_t k = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(hip::model::inverse_dynamics(p, s[k].q, s[k].qdot, s[k].qddot));
    k = (k + 1) % s.size();
  }
}

// MuJoCo's closed-loop inverse dynamics: tree state from the loop, mj_rne, projection.
void BM_MujocoClosedLoopRne(benchmark::State& st) {
  const auto& s = samples();
  hip::sim::ClosedLoopInverseDynamics id(params());
  std::size_t k = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(
        id.torques(s[k].theta, s[k].q, s[k].thetadot, s[k].thetaddot, hip::sim::TreeForces::kRne));
    k = (k + 1) % s.size();
  }
}

void BM_MujocoClosedLoopInverse(benchmark::State& st) {
  const auto& s = samples();
  hip::sim::ClosedLoopInverseDynamics id(params());
  std::size_t k = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(id.torques(s[k].theta, s[k].q, s[k].thetadot, s[k].thetaddot,
                                        hip::sim::TreeForces::kInverse));
    k = (k + 1) % s.size();
  }
}

// mj_inverse alone on the open tree (state prepared outside the timed loop).
void BM_MujocoInverseOnly(benchmark::State& st) {
  const auto& s = samples();
  hip::sim::ClosedLoopInverseDynamics id(params());
  id.set_state(s[100].theta, s[100].q, s[100].thetadot, s[100].thetaddot);
  const mjModel* m = id.mujoco().model();
  mjData* d = id.mujoco().data();
  for (auto _ : st) {
    mj_inverse(m, d);
    benchmark::DoNotOptimize(d->qfrc_inverse[0]);
  }
}

BENCHMARK(BM_ModelInverseKinematics)->Unit(benchmark::kNanosecond);
BENCHMARK(BM_ModelForwardKinematics)->Unit(benchmark::kNanosecond);
BENCHMARK(BM_ModelJacobians)->Unit(benchmark::kNanosecond);
BENCHMARK(BM_ModelMotorTorques)->Unit(benchmark::kNanosecond);
BENCHMARK(BM_ModelBodyMotions)->Unit(benchmark::kNanosecond);
BENCHMARK(BM_ModelIkJacobianDynamics)->Unit(benchmark::kNanosecond);
BENCHMARK(BM_ModelFusedInverseDynamics)->Unit(benchmark::kNanosecond);
BENCHMARK(BM_ModelInverseDynamicsFromParameters)->Unit(benchmark::kNanosecond);
BENCHMARK(BM_MujocoClosedLoopRne)->Unit(benchmark::kNanosecond);
BENCHMARK(BM_MujocoClosedLoopInverse)->Unit(benchmark::kNanosecond);
BENCHMARK(BM_MujocoInverseOnly)->Unit(benchmark::kNanosecond);

// Console output as usual, and the per-iteration CPU times kept for the ratio line.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      if (r.run_type == Run::RT_Iteration && r.error_occurred == false) {
        // all benchmarks are in ns; CPU time, because the machine is shared and wall time
        // includes other processes' turns.
        ns_[r.run_name.function_name] = r.GetAdjustedCPUTime();
      }
    }
    ConsoleReporter::ReportRuns(runs);
  }
  double ns(const std::string& name) const {
    const auto it = ns_.find(name);
    return it == ns_.end() ? 0.0 : it->second;
  }

 private:
  std::map<std::string, double> ns_;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  const double model = reporter.ns("BM_ModelFusedInverseDynamics");
  const double separate = reporter.ns("BM_ModelIkJacobianDynamics");
  const double engine = reporter.ns("BM_MujocoClosedLoopRne");
  const double engine_inv = reporter.ns("BM_MujocoClosedLoopInverse");
  const double inverse_only = reporter.ns("BM_MujocoInverseOnly");
  if (model > 0.0 && engine > 0.0) {
    std::printf(
        "model_fused_ik_j_id_ns=%.1f model_separate_ik_j_id_ns=%.1f engine_closed_loop_ns=%.1f "
        "engine_closed_loop_mj_inverse_ns=%.1f mj_inverse_ns=%.1f ratio_engine_over_model=%.1f "
        "ratio_engine_over_separate=%.1f ratio_mj_inverse_over_model=%.1f\n",
        model, separate, engine, engine_inv, inverse_only, engine / model,
        separate > 0.0 ? engine / separate : 0.0, inverse_only / model);
    std::printf("target (>= 20x the engine's closed-loop inverse dynamics, < 2000 ns): %s\n",
                (engine / model >= 20.0 && model < 2000.0) ? "met" : "NOT met");
  }
  benchmark::Shutdown();
  return 0;
}
