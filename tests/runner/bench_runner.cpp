// tests/runner/bench_runner.cpp: real-time factor (simulated s per wall s, one core) of the plant
// alone and of the full lockstep loop (firmware node, bus with bit timing and arbitration, three
// EPOS4 emulators, plant), measured in the same run on the same motion: the full loop on the
// paper trajectory first, then the plant alone fed the very currents the drives asked for in it.
// Targets: full loop >= 20x real time, and full loop <= 1.5x the cost of the plant
// alone. Prints the figures; never fails on timing (ctest label bench runs a short form).
// Measurement: both figures are thread CPU time of the measured stretch only (bring-up, whose
// cycles hold the plant on its home lock, is excluded from both), and the loop runs without the
// runner's per-step plant timer (options.measure_plant_cpu: two system calls per sub-step would
// inflate the loop it measures). For callgrind, the two stretches are the functions full_loop and
// plant_alone: valgrind --tool=callgrind --toggle-collect='*full_loop*' gives the loop's
// instructions, and Plant::step inside it the plant's share.
//   bench_runner [--seconds S]   S of the paper trajectory (default 3)
#include <time.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "firmware/model/default_parameters.hpp"
#include "sim/runner/paper_run.hpp"

using namespace hip::sim;
using namespace hip::sim::runner;

namespace {
// CPU time of this thread: "on one core" even when the machine is shared (wall time is printed
// too).
double cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
}  // namespace

__attribute__((noinline)) void full_loop(LockstepRunner& r, int cycles,
                                         std::vector<std::array<MotorCommand, 3>>& commands) {
  for (int k = 0; k < cycles; ++k) {
    r.cycle();
    commands.push_back(
        {r.drive(0).last_command(), r.drive(1).last_command(), r.drive(2).last_command()});
  }
}

__attribute__((noinline)) void plant_alone(Plant& plant,
                                           const std::vector<std::array<MotorCommand, 3>>& commands,
                                           int substeps) {
  for (const auto& c : commands)
    for (int s = 0; s < substeps; ++s) plant.step(1e-4, c);
}

int main(int argc, char** argv) {
  double seconds = 3.0;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--seconds") == 0 && i + 1 < argc) {
      seconds = std::stod(argv[++i]);
    } else {
      std::fprintf(stderr, "bench_runner: error: unknown argument %s\n", argv[i]);
      return 2;
    }
  }
  using Clock = std::chrono::steady_clock;
  const auto p = hip::model::default_parameters<double>();
  LockstepOptions o = paper_options(p, p, true);
  o.record_bus = false;
  LockstepRunner r(o);
  r.bring_up();
  r.host().command(hip::control::CommandType::kRunPaper);
  const int cycles = static_cast<int>(seconds * 1000.0);
  // Record the drives' commands of the measured stretch for the plant-alone replay.
  std::vector<std::array<MotorCommand, 3>> commands;
  commands.reserve(static_cast<std::size_t>(cycles));
  const Eigen::Vector3d q_start = r.plant().q();
  const auto t0 = Clock::now();
  const double c0 = cpu_s();
  full_loop(r, cycles, commands);
  const double full_cpu = cpu_s() - c0;
  const double full_wall = std::chrono::duration<double>(Clock::now() - t0).count();

  PlantOptions po;
  Plant plant(p, po);
  plant.reset(q_start);
  const auto t1 = Clock::now();
  const double c1 = cpu_s();
  plant_alone(plant, commands, o.substeps);
  const double plant_cpu = cpu_s() - c1;
  const double plant_wall = std::chrono::duration<double>(Clock::now() - t1).count();

  const double sim = static_cast<double>(cycles) * 1e-3;
  const double rtf_full = sim / full_cpu, rtf_plant = sim / plant_cpu;
  std::printf("bench_runner: %.2f s of the paper trajectory, 10 exchanges per 1 ms cycle\n", sim);
  std::printf("  plant alone:          real-time factor %8.1f  (%.3f s CPU, %.3f s wall)\n",
              rtf_plant, plant_cpu, plant_wall);
  std::printf(
      "  full lockstep loop:   real-time factor %8.1f  (%.3f s CPU, %.3f s wall)   target >= 20\n",
      rtf_full, full_cpu, full_wall);
  std::printf("  full loop / plant:    cost ratio       %8.2f                  target <= 1.5\n",
              full_cpu / plant_cpu);
  std::printf(
      "  per simulated ms:     plant %.1f us CPU, full loop %.1f us, ours (difference) %.1f us\n",
      1e6 * plant_cpu / static_cast<double>(cycles), 1e6 * full_cpu / static_cast<double>(cycles),
      1e6 * (full_cpu - plant_cpu) / static_cast<double>(cycles));
  return 0;
}
