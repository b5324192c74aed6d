// sim/runner/realtime_sim.hpp: the real-time simulator: the emulated EPOS4 drives and the plant
// against wall-clock time (CLOCK_MONOTONIC, absolute sleeps) on any bus backend
// (hal::open_bus: udp:..., socketcan:vcan0, virtual:NAME), so the firmware can run as its own
// process against it exactly as against real drives. Every `step` (0.1 ms) the frames that have
// arrived go to the drives, the drives step with the plant's feedback and the plant steps under
// their current commands. It never waits on the bus (receive polls), and it reports when it falls
// behind real time: steps that started later than `lag_tolerance` after their deadline (count and
// worst lag), on stderr once when it first happens and in the summary. As in lockstep, the
// mechanism rests on its home lock until all emulated drives are in operation enabled.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "firmware/model/parameters.hpp"
#include "hal/can.hpp"
#include "sim/plant/plant.hpp"

namespace hip::sim::runner {

struct RealtimeOptions {
  std::string bus = "udp";
  model::Parameters<double> parameters{};
  PlantOptions plant{};
  std::vector<int> nodes{1, 2, 3};     // emulated drives (node id = axis + 1)
  double duration_s = 0;               // 0: until stop is set (SIGINT / SIGTERM)
  hal::Nanos step = 100'000;
  hal::Nanos lag_tolerance = 1'000'000;
  std::string out_dir;                 // telemetry.csv, bus.log (candump -l), plots; empty: none
  bool plots = false;
};

struct RealtimeReport {
  std::uint64_t steps = 0;
  std::uint64_t late_steps = 0;        // started more than lag_tolerance after their deadline
  hal::Nanos worst_lag = 0;
  double mean_lag_us = 0;
  std::uint64_t frames_received = 0;
  std::uint64_t frames_sent = 0;
  double simulated_s = 0;
  std::array<std::uint16_t, 3> statusword{};
  Eigen::Vector3d q = Eigen::Vector3d::Zero();
};

// Throws std::runtime_error with one line when the bus cannot be opened or a node is invalid.
RealtimeReport run_realtime(const RealtimeOptions& options, const std::atomic<bool>& stop);

}  // namespace hip::sim::runner
