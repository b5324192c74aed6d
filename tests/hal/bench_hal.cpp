// tests/hal/bench_hal.cpp: bus throughput and latency, side by side in one run.
//   virtual bus: frames per second through send + receive (target >= 5 M frames/s);
//   software bus (UDP multicast on loopback): round trip C++ -> C++ echo thread -> C++,
//     median and p99 (target p99 < 200 us);
//   the same round trip with python-can's udp_multicast bus as the echo peer, and python-can
//     talking to itself (both measured here, in this run, for comparison).
// Run inside run_in_netns.sh (multicast). `--short` uses few iterations (the ctest form).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "hal/linux/monotonic_clock.hpp"
#include "hal/open_bus.hpp"
#include "hal/virtual/virtual_bus.hpp"

namespace hip::hal {
namespace {

bool g_short = false;
constexpr const char* kBus = "udp:239.74.163.2:43127";

int round_trips() { return g_short ? 200 : 5000; }

void report(benchmark::State& state, std::vector<double>& us) {
  if (us.empty()) return;
  std::sort(us.begin(), us.end());
  state.counters["median_us"] = us[us.size() / 2];
  state.counters["p99_us"] =
      us[static_cast<std::size_t>(0.99 * static_cast<double>(us.size() - 1))];
  state.counters["max_us"] = us.back();
}

void BM_VirtualBusFrames(benchmark::State& state) {
  ManualClock clock;
  VirtualBus bus(clock, {.max_endpoints = static_cast<std::size_t>(state.range(0)),
                         .bitrate = static_cast<std::uint32_t>(state.range(1))});
  std::vector<VirtualEndpoint*> eps;
  for (int i = 0; i < state.range(0); ++i) eps.push_back(bus.open_endpoint());
  CanFrame f;
  f.id = 0x181;
  f.len = 8;
  CanFrame out;
  std::int64_t delivered = 0;
  for (auto _ : state) {
    eps[0]->send(f);
    clock.advance(200'000);  // past any bit time: the frame has arrived
    for (std::size_t i = 1; i < eps.size(); ++i) {
      delivered += eps[i]->receive(out, clock.now()).status == RecvStatus::kFrame;
    }
    benchmark::DoNotOptimize(out);
  }
  if (delivered != static_cast<std::int64_t>(state.iterations()) * (state.range(0) - 1)) {
    state.SkipWithError("frames were lost");
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_VirtualBusFrames)
    ->Args({2, 0})
    ->Args({2, 1'000'000})
    ->Args({4, 1'000'000})
    ->ArgNames({"endpoints", "bitrate"});

void BM_SoftwareBusRoundTrip(benchmark::State& state) {
  auto client = open_bus(kBus);
  auto echo = open_bus(kBus);
  if (!client || !echo) {
    state.SkipWithError((client.error + echo.error).c_str());
    return;
  }
  const CanFilter even[] = {{.id = 0x100, .mask = kStdIdMask}};
  echo.bus->set_filters(even);
  std::atomic<bool> stop{false};
  std::thread peer([&] {
    CanFrame f;
    while (!stop) {
      if (echo.bus->receive(f, monotonic_clock().now() + 50'000'000).status == RecvStatus::kFrame) {
        f.id = 0x101;
        echo.bus->send(f);
      }
    }
  });
  std::vector<double> us;
  CanFrame f;
  f.id = 0x100;
  f.len = 8;
  for (auto _ : state) {
    const Nanos t0 = monotonic_clock().now();
    client.bus->send(f);
    CanFrame back;
    if (client.bus->receive(back, t0 + 1'000'000'000).status != RecvStatus::kFrame) {
      state.SkipWithError("no echo within 1 s");
      break;
    }
    us.push_back(static_cast<double>(monotonic_clock().now() - t0) * 1e-3);
  }
  stop = true;
  peer.join();
  report(state, us);
}

struct Python {
  FILE* pipe = nullptr;
  explicit Python(const std::string& args) {
    const std::string cmd = std::string(HIP_PYTHON) + " " + HIP_PEER_SCRIPT + " " + args;
    pipe = popen(cmd.c_str(), "r");
  }
  ~Python() {
    if (pipe) pclose(pipe);
  }
  std::string line() {
    char buf[512];
    if (!pipe || !fgets(buf, sizeof buf, pipe)) return {};
    std::string s = buf;
    if (!s.empty() && s.back() == '\n') s.pop_back();
    return s;
  }
};

void BM_PythonCanEchoPeerRoundTrip(benchmark::State& state) {
  auto client = open_bus(kBus);
  if (!client) {
    state.SkipWithError(client.error.c_str());
    return;
  }
  const auto n = static_cast<int>(state.max_iterations);
  Python py(std::string("echo 239.74.163.2 43127 ").append(std::to_string(n)));
  if (py.line() != "ready") {
    state.SkipWithError("python-can echo peer did not start");
    return;
  }
  std::vector<double> us;
  CanFrame f;
  f.id = 0x100;
  f.len = 8;
  for (auto _ : state) {
    const Nanos t0 = monotonic_clock().now();
    client.bus->send(f);
    CanFrame back;
    if (client.bus->receive(back, t0 + 2'000'000'000).status != RecvStatus::kFrame) {
      state.SkipWithError("no echo from python-can within 2 s");
      break;
    }
    us.push_back(static_cast<double>(monotonic_clock().now() - t0) * 1e-3);
  }
  report(state, us);
}

// python-can to python-can (its own bus on both ends), timed by python itself.
void BM_PythonCanToPythonCanRoundTrip(benchmark::State& state) {
  for (auto _ : state) {
    Python py(std::string("rtt 239.74.163.2 43127 ").append(std::to_string(round_trips())));
    const std::string line = py.line();  // "median_us M p99_us P n N"
    double median = 0, p99 = 0;
    int n = 0;
    if (std::sscanf(line.c_str(), "median_us %lf p99_us %lf n %d", &median, &p99, &n) != 3) {
      state.SkipWithError(("python-can rtt failed: " + line).c_str());
      break;
    }
    state.counters["median_us"] = median;
    state.counters["p99_us"] = p99;
    state.counters["round_trips"] = n;
  }
}

}  // namespace
}  // namespace hip::hal

int main(int argc, char** argv) {
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (std::strcmp(argv[i], "--short") == 0) {
      hip::hal::g_short = true;
    } else {
      args.push_back(argv[i]);
    }
  }
  int n = static_cast<int>(args.size());
  benchmark::RegisterBenchmark("BM_SoftwareBusRoundTrip", hip::hal::BM_SoftwareBusRoundTrip)
      ->Iterations(hip::hal::round_trips())
      ->UseRealTime();
  benchmark::RegisterBenchmark("BM_PythonCanEchoPeerRoundTrip",
                               hip::hal::BM_PythonCanEchoPeerRoundTrip)
      ->Iterations(hip::hal::round_trips())
      ->UseRealTime();
  benchmark::RegisterBenchmark("BM_PythonCanToPythonCanRoundTrip",
                               hip::hal::BM_PythonCanToPythonCanRoundTrip)
      ->Iterations(1)
      ->UseRealTime();
  benchmark::Initialize(&n, args.data());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
