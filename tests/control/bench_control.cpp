// tests/control/bench_control.cpp: cost of Controller::step (everything of the cycle, 3 axes:
// feedback, forward kinematics, trajectory sample, IK and rates, computed-torque feedforward,
// PID, supervisor, telemetry) in ns and as a fraction of the 1 ms period; target < 1 %.
// The inputs are recorded first from a closed-loop run of the paper trajectory against the
// stand-in plant, then replayed to fresh controllers (double and float side by side), so the
// plant's cost is not in the figure. Prints per scalar type the planning step's cost and the
// distribution of all steps; the median and p99 are the figures to quote on a shared machine
// (the max and the mean include preemption by other processes).
// Usage: bench_control [--steps N]   (default 12000: bring-up, approach, all of eq. 36, stop)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <vector>

#include "tests/control/rig.hpp"

namespace hip::control {
namespace {

template <typename S>
void bench(const char* name, const std::vector<ControllerInput<double>>& recorded) {
  std::vector<ControllerInput<S>> inputs;
  inputs.reserve(recorded.size());
  for (const auto& r : recorded) inputs.push_back(test::convert_input<S>(r));
  const auto params = model::default_parameters<S>();
  auto ctl = std::make_unique<Controller<S, 256>>(default_controller_config(params));
  ControllerOutput<S> out;
  std::vector<double> ns(inputs.size());
  for (std::size_t k = 0; k < inputs.size(); ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    ctl->step(inputs[k], out);
    const auto t1 = std::chrono::steady_clock::now();
    ns[k] = std::chrono::duration<double, std::nano>(t1 - t0).count();
  }
  double sum = 0;
  for (double v : ns) sum += v;
  const double mean = sum / static_cast<double>(ns.size());
  std::vector<double> sorted = ns;
  std::sort(sorted.begin(), sorted.end());
  const double median = sorted[sorted.size() / 2];
  const double p99 = sorted[sorted.size() * 99 / 100];
  const double mx = sorted.back();
  const auto worst = static_cast<std::size_t>(std::max_element(ns.begin(), ns.end()) - ns.begin());
  // The step that received the run-paper command plans the approach and stop quintics.
  std::printf("control_step %-6s planning step %.0f ns\n", name, ns[10]);
  std::printf(
      "control_step %-6s steps %zu  mean %7.0f ns  median %7.0f ns  p99 %7.0f ns  max %8.0f ns"
      "  mean/period %.3f %%  p99/period %.3f %%  worst at step %zu  final mode %s\n",
      name, ns.size(), mean, median, p99, mx, mean / 1e4, p99 / 1e4, worst,
      std::string(mode_name(out.mode)).c_str());
}

}  // namespace
}  // namespace hip::control

int main(int argc, char** argv) {
  using namespace hip::control;
  int steps = 12000;
  for (int i = 1; i + 1 < argc; ++i)
    if (std::strcmp(argv[i], "--steps") == 0) steps = std::atoi(argv[i + 1]);
  if (steps < 20) {
    std::fprintf(stderr, "bench_control: --steps must be at least 20\n");
    return 2;
  }
  // Record the inputs of a closed-loop run.
  auto rig = std::make_unique<test::Rig>(
      default_controller_config(hip::model::default_parameters<double>()));
  std::vector<ControllerInput<double>> recorded;
  recorded.reserve(static_cast<std::size_t>(steps));
  ControllerInput<double> last;
  rig->inject = [&](ControllerInput<double>& in) { last = in; };
  for (int k = 0; k < steps; ++k) {
    const CommandType c = k == 3    ? CommandType::kEnable
                          : k == 10 ? CommandType::kRunPaper
                                    : CommandType::kNone;
    rig->step(c);
    recorded.push_back(last);
  }
  std::printf("recorded %d cycles, final mode %s\n", steps,
              std::string(mode_name(rig->out.mode)).c_str());
  bench<double>("double", recorded);
  bench<float>("float", recorded);
  return 0;
}
