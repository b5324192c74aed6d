// tests/plant/bench_plant.cpp: real-time factor (simulated s per wall s) of the plant alone at the
// lockstep exchange step (0.1 ms), driven by current demands as the drives would, side by side for
// the multirate coupling (mechanism every 1 ms, the default) and for integrating the mechanism at
// every step. Prints the figures; never fails on timing.
//   bench_plant [simulated seconds, default 1]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>

#include "firmware/model/default_parameters.hpp"
#include "sim/plant/plant.hpp"

namespace {

double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

void measure(const char* name, double mechanics_interval, double seconds) {
  using namespace hip;
  sim::PlantOptions o;
  o.mechanics_interval = mechanics_interval;
  sim::Plant plant(model::leg_payload_parameters<double>(), o);
  plant.reset(Eigen::Vector3d(0.1, 0.2, -0.1));
  const double dt = 1e-4;
  const long steps = std::lround(seconds / dt);
  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = cpu_seconds();
  for (long k = 0; k < steps; ++k) {
    const double s = static_cast<double>(k / 10) * 1e-3;  // demand changes at each 1 ms SYNC
    const std::array<sim::MotorCommand, 3> c = {sim::MotorCommand{2.0 * std::sin(7.0 * s), true},
                                                sim::MotorCommand{-1.5 * std::cos(5.0 * s), true},
                                                sim::MotorCommand{3.0 * std::sin(3.0 * s + 1.0), true}};
    plant.step(dt, c);
  }
  const double cpu = cpu_seconds() - cpu0;
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  std::printf("plant alone, %-34s dt 0.1 ms: real-time factor %7.2f (wall) %7.2f (cpu), %6.1f us per step, "
              "%ld Simbody steps, loop closure %.1e rad\n",
              name, seconds / wall, seconds / cpu, 1e6 * wall / static_cast<double>(steps),
              plant.mechanism().integrator_steps(), plant.loop_closure_error());
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 1.0;
  if (!(seconds > 0.0)) {
    std::fprintf(stderr, "bench_plant: simulated seconds must be positive, got '%s'\n", argv[1]);
    return 2;
  }
  measure("mechanism every 1 ms (default)", 1e-3, seconds);
  measure("mechanism every 0.1 ms step", 1e-4, seconds / 5.0);
  return 0;
}
