// tests/plant/bench_plant.cpp: real-time factor (simulated s per CPU s, and per wall s) of the
// plant alone at the lockstep exchange step (0.1 ms), driven by current demands as the drives would
// (a new demand at each 1 ms SYNC), side by side for the mechanism integrators and intervals of
// sim/plant/mechanism.hpp; the default's figure is printed last. Also the cost of one constrained
// Simbody evaluation (CPU us) and how many an interval takes. Never fails on timing.
//   bench_plant [simulated seconds, default 1] [default]   ("default": only the default variant,
//   e.g. under valgrind --tool=callgrind to count instructions per simulated ms)
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string_view>

#include "firmware/model/default_parameters.hpp"
#include "sim/plant/plant.hpp"

namespace {

using hip::sim::MechanismIntegrator;

double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

struct Variant {
  const char* name;
  MechanismIntegrator integrator;
  double mechanics_interval;  // s
  double max_step;            // s
  double share;               // of the simulated time (the slow ones run shorter)
  double constraint_tolerance = hip::sim::PlantOptions{}.constraint_tolerance;  // rad
};

// Returns the CPU real-time factor.
double measure(const Variant& v, double seconds) {
  using namespace hip;
  sim::PlantOptions o;
  o.integrator = v.integrator;
  o.mechanics_interval = v.mechanics_interval;
  o.max_step = v.max_step;
  o.constraint_tolerance = v.constraint_tolerance;
  sim::Plant plant(model::leg_payload_parameters<double>(), o);
  plant.reset(Eigen::Vector3d(0.1, 0.2, -0.1));
  const double dt = 1e-4;
  const double simulated = seconds * v.share;
  const long steps = std::max(10L, std::lround(simulated / dt));
  const long evaluations0 = plant.mechanism().evaluations();
  const long projections0 = plant.mechanism().projections();
  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = cpu_seconds();
  for (long k = 0; k < steps; ++k) {
    const double s = static_cast<double>(k / 10) * 1e-3;  // demand changes at each 1 ms SYNC
    const std::array<sim::MotorCommand, 3> c = {
        sim::MotorCommand{2.0 * std::sin(7.0 * s), true},
        sim::MotorCommand{-1.5 * std::cos(5.0 * s), true},
        sim::MotorCommand{3.0 * std::sin(3.0 * s + 1.0), true}};
    plant.step(dt, c);
  }
  const double cpu = cpu_seconds() - cpu0;
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const double t = static_cast<double>(steps) * dt;
  const auto evaluations = static_cast<double>(plant.mechanism().evaluations() - evaluations0);
  const auto projections = static_cast<double>(plant.mechanism().projections() - projections0);
  std::printf(
      "  %-44s real-time factor %7.2f cpu %7.2f wall, %5.2f evaluations per ms at %5.1f us cpu "
      "each (all plant cpu / evaluations), %4.2f projections per ms, loop closure %.1e rad\n",
      v.name, t / cpu, t / wall, evaluations / (t * 1e3), 1e6 * cpu / std::max(1.0, evaluations),
      projections / (t * 1e3), plant.loop_closure_error());
  return t / cpu;
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 1.0;
  if (!(seconds > 0.0)) {
    std::fprintf(stderr, "bench_plant: simulated seconds must be positive, got '%s'\n", argv[1]);
    return 2;
  }
  const Variant variants[] = {
      {"rkn4 reduced on the tree, every 1 ms (default)", MechanismIntegrator::rkn4_reduced, 1e-3,
       1e-3, 1.0},
      {"rk4 constrained, every 1 ms", MechanismIntegrator::rk4, 1e-3, 1e-3, 1.0},
      {"simbody RK3 fixed 1 ms, every 1 ms", MechanismIntegrator::simbody_rk3_fixed, 1e-3, 1e-3,
       0.5},
      {"simbody RK-Merson 1e-6, every 1 ms (before)", MechanismIntegrator::merson, 1e-3, 1e-3, 0.5},
      {"simbody RK-Merson 1e-6, every 0.1 ms step", MechanismIntegrator::merson, 1e-4, 1e-3, 0.1},
  };
  std::printf(
      "plant alone (leg payload, 12:1 gears, dt 0.1 ms, current demands stepped at 1 ms), %.2f "
      "s:\n",
      seconds);
  if (argc > 2 && std::string_view(argv[2]) == "default") {
    measure(variants[0], seconds);
    return 0;
  }
  double rtf[std::size(variants)];
  for (std::size_t i = 0; i < std::size(variants); ++i) rtf[i] = measure(variants[i], seconds);
  std::printf("default (%s): real-time factor %.2f (cpu), %.2fx the RK-Merson plant it replaced\n",
              variants[0].name, rtf[0], rtf[0] / rtf[3]);
  return 0;
}
