// sim/runner/realtime_sim.hpp: the real-time simulator: the emulated EPOS4 drives and the plant
// against wall-clock time (CLOCK_MONOTONIC, absolute sleeps) on any bus backend
// (hal::open_bus: udp:..., socketcan:vcan0, virtual:NAME), so the firmware can run as its own
// process against it exactly as against real drives. The drives and the plant exchange current
// and angle every `step` (0.1 ms) on absolute deadlines; between two steps the loop waits ON THE
// BUS, so a frame is handed to the drives the moment it arrives: a SYNC is answered with its
// TPDOs within the wake-up latency (tens of us), as a real EPOS4 answers within microseconds.
// (The first version slept to each 0.1 ms deadline and then polled: a SYNC waited up to a whole
// step plus the step's work, and the firmware's collection deadline passed: feedback_missing.)
//
// Phase-locked to the SYNC, as lockstep is (lockstep_runner.hpp). A SYNC's arrival (the kernel's
// receive stamp) is an exchange instant of its own (sync_exchange.hpp, the same as lockstep's):
// the plant is brought to it, the drives sense the motors at that instant and latch, the plant
// ends its mechanics interval there (Plant::close_interval) once their TPDOs are out, the
// synchronous RPDOs' torque applies from it, and the step schedule restarts from it
// (t_sync + k * step). Why: the drives change torque only at SYNCs, so each mechanics interval
// carries one torque demand, and the pose paired with a cycle is the pose the drives measured.
// A grid and intervals at a phase of their own would make each run's tracking error depend on
// that phase: the logged pose up to 0.9 ms older than its stamp, and torque steps averaged across
// interval boundaries. The plant's interval is 1.5x mechanics_interval here, as the fallback when
// SYNCs are late or absent.
//
// It reports when it falls behind real time: steps that started later than `lag_tolerance` after
// their deadline (count and worst lag), on stderr once when it first happens and in the summary,
// and the SYNC-to-TPDO answer time (receive of the SYNC to the send of the last TPDO). As in
// lockstep, the mechanism rests on its home lock until all emulated drives are in operation
// enabled. Optionally it writes the true pose at every SYNC with its CLOCK_MONOTONIC stamp
// (pose_log, which goes on at the plant's clock when SYNCs stop), so that the firmware's desired
// pose (its telemetry, same clock) can be joined to it for the tracking error of a two-process run
// (tests/runner/two_process_paper.py).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "firmware/model/parameters.hpp"
#include "hal/can.hpp"
#include "sim/epos/epos4_drive.hpp"
#include "sim/plant/plant.hpp"

namespace hip::sim::runner {

struct RealtimeOptions {
  std::string bus = "udp";
  model::Parameters<double> parameters{};
  PlantOptions plant{};
  Eigen::Vector3d q0 = Eigen::Vector3d::Zero();     // the platform's pose at power-up
  std::array<epos::DriveConfig, 3> drive_config{};  // the drives' cascade (load_tuned_gains.hpp)
  std::vector<int> nodes{1, 2, 3};                  // emulated drives (node id = axis + 1)
  double duration_s = 0;                            // 0: until stop is set (SIGINT / SIGTERM)
  hal::Nanos step = 100'000;
  hal::Nanos lag_tolerance = 1'000'000;
  std::string out_dir;  // telemetry.csv, bus.log (candump -l), plots; empty: none
  bool plots = false;
  // CSV "t_mono_ns,q1,q2,q3,at_sync": the plant's true orientation (rad) at each SYNC's arrival
  // (at_sync 1), which is the row's time (CLOCK_MONOTONIC), and, while no SYNC has come for
  // 1.5 ms (the master is gone or silent), every 1.5 ms on the plant's clock (at_sync 0); empty:
  // none. Like out_dir's logs it streams to disk (flushed at least every 50 ms) and is opened
  // before the run.
  std::string pose_log;
};

struct RealtimeReport {
  std::uint64_t steps = 0;
  std::uint64_t late_steps = 0;  // started more than lag_tolerance after their deadline
  hal::Nanos worst_lag = 0;
  double mean_lag_us = 0;
  std::uint64_t syncs = 0;            // SYNC frames received
  hal::Nanos sync_answer_median = 0;  // SYNC received -> its TPDOs sent (wall time)
  hal::Nanos sync_answer_p99 = 0;
  hal::Nanos sync_answer_max = 0;
  std::uint64_t sync_answers_counted = 0;  // the statistics cover the first this many SYNCs
  std::uint64_t frames_received = 0;
  std::uint64_t frames_sent = 0;
  double simulated_s = 0;
  std::array<std::uint16_t, 3> statusword{};
  Eigen::Vector3d q = Eigen::Vector3d::Zero();
};

// Throws std::runtime_error with one line when the bus cannot be opened or a node is invalid.
RealtimeReport run_realtime(const RealtimeOptions& options, const std::atomic<bool>& stop);

}  // namespace hip::sim::runner
