// tests/app/bench_app.cpp: the node's full cycle (CANopen master + control step + host protocol
// server + telemetry) in ns per cycle, against three emulated EPOS4 drives on the virtual bus in
// lockstep, as a fraction of the 1 ms period. Only the node's own calls (begin_cycle and
// finish_cycle) are timed (manual time); the drives' and bus's work in between is not.
//   bench_app [--benchmark_min_time=...]     the ctest form uses 0.01 s (cannot fail on timing)
#include <benchmark/benchmark.h>

#include <chrono>
#include <memory>

#include "tests/app/node_rig.hpp"

namespace {

using namespace hip;
using Clock = std::chrono::steady_clock;

Clock::time_point g_t0;
double g_node_s = 0;

void time_node(bool inside) {
  if (inside) {
    g_t0 = Clock::now();
  } else {
    g_node_s += std::chrono::duration<double>(Clock::now() - g_t0).count();
  }
}

std::unique_ptr<app::test::NodeRig> enabled_rig() {
  auto rig = std::make_unique<app::test::NodeRig>();
  rig->set_recording(false);
  rig->start_up();
  rig->command(app::host::Command::kEnable, 1);
  rig->run_until([&] { return rig->node().controller().mode() == control::Mode::kEnabled; }, 1000);
  return rig;
}

void run_cycles(benchmark::State& state, app::test::NodeRig& rig, bool jog) {
  rig.around_node = time_node;
  std::uint8_t seq = 10;
  double total = 0;
  std::int64_t n = 0;
  for (auto _ : state) {
    if (jog && n % 20 == 0) {  // back and forth (2 s each way), so it stays in the workspace
      const double s = (n / 2000) % 2 == 0 ? 1.0 : -1.0;
      rig.jog(control::JogFrame::kPlatform, 0.05 * s, -0.05 * s, 0.02 * s, seq++);
    }
    g_node_s = 0;
    rig.cycle();
    state.SetIterationTime(g_node_s);
    total += g_node_s;
    ++n;
  }
  rig.around_node = nullptr;
  const double ns = n ? 1e9 * total / static_cast<double>(n) : 0;
  state.counters["ns_per_cycle"] = ns;
  state.counters["pct_of_1ms"] = ns / 1e6 * 100.0;
  state.counters["mode"] = static_cast<double>(rig.node().controller().mode());
}

void BM_NodeCycleHolding(benchmark::State& state) {
  auto rig = enabled_rig();
  run_cycles(state, *rig, false);
}

void BM_NodeCycleJogging(benchmark::State& state) {
  auto rig = enabled_rig();
  run_cycles(state, *rig, true);
}

void BM_NodeCyclePaperTrajectory(benchmark::State& state) {
  auto rig = enabled_rig();
  rig->command(app::host::Command::kRunTrajectory, 2, 0);
  rig->run_until([&] { return rig->node().controller().mode() == control::Mode::kMoving; }, 2000);
  run_cycles(state, *rig, false);
}

}  // namespace

BENCHMARK(BM_NodeCycleHolding)->UseManualTime()->Unit(benchmark::kNanosecond);
BENCHMARK(BM_NodeCycleJogging)->UseManualTime()->Unit(benchmark::kNanosecond);
BENCHMARK(BM_NodeCyclePaperTrajectory)->UseManualTime()->Unit(benchmark::kNanosecond);
BENCHMARK_MAIN();
