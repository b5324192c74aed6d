// sim/runner/lockstep_runner.hpp: the lockstep co-simulation of the whole joint: the firmware's
// controller node (firmware/app/controller_node.hpp, the very node a user flashes, commanded
// through lockstep_host.hpp), the in-process CAN bus with its bit-time model (hal/virtual,
// 1 Mbit/s, worst-case stuffing) and identifier arbitration, three emulated EPOS4 drives
// (sim/epos) and the multibody plant (sim/plant), on the one lockstep loop
// (lockstep_harness.hpp, which gives the sub-step order) with the plant as its mechanism
// (plant_mechanism.hpp). Per 1 ms cycle k: node.begin_cycle(k * period) sends SYNC; at the
// collect offset node.finish_cycle(now, now) collects, runs the control step, sends the RPDOs,
// SDO/NMT and the host stage (host frames decoded, one status frame on the bus). At the SYNC's
// arrival (0.05 ms on the wire) the plant ends its mechanics interval, the drives sense the
// motors there and latch, and the plant's true state is sampled for the cycle's telemetry: the
// tracking error pairs the cycle's desired pose with the pose the drives measured, at the same
// instant (the real-time runner, realtime_sim.hpp, pairs them the same way).
//
// Determinism: nothing reads wall time, threads or uninitialised memory; `seed` chooses the
// drives' power-up times and the encoders' index offsets (the firmware is told the offsets, as
// a calibrated machine would be), so the same seed gives bit-identical logs.
// Watchdog: instead of hanging, the runner throws LockstepStall with one line naming who did not
// answer: a drive that sent no TPDO for watchdog_tpdo_cycles cycles while the master is
// operational, the plant (an exception from its step), the node stuck in configuration (not
// operational after config_timeout, or the master failed), or a condition awaited by run_until.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "firmware/app/controller_node.hpp"
#include "firmware/app/node_config.hpp"
#include "firmware/control/controller_io.hpp"
#include "firmware/model/homing_parameters.hpp"
#include "firmware/model/parameters.hpp"
#include "hal/clock.hpp"
#include "hal/virtual/fault_injection.hpp"
#include "hal/virtual/virtual_bus.hpp"
#include "sim/epos/epos4_drive.hpp"
#include "sim/plant/plant.hpp"
#include "sim/runner/lockstep_harness.hpp"
#include "sim/runner/lockstep_host.hpp"
#include "sim/runner/plant_mechanism.hpp"
#include "sim/runner/telemetry_log.hpp"
#include "sim/runner/torque_override.hpp"

namespace hip::sim::runner {

// The drives' cascade gains for homing the mechanism from pose q0 (lockstep_runner.cpp).
std::array<epos::DriveConfig, 3> homing_drive_configs(const model::Parameters<double>& p,
                                                      const Eigen::Vector3d& q0);

struct LockstepOptions {
  model::Parameters<double> plant_parameters{};       // the simulated world
  control::ControllerConfig<app::Real> controller{};  // the firmware's (its own model inside)
  PlantOptions plant{};
  Eigen::Vector3d q0 = Eigen::Vector3d::Zero();  // the platform's pose at power-up
  hal::Nanos period = 1'000'000;
  int substeps = 10;                    // drive/plant exchanges per period
  hal::Nanos collect_offset = 500'000;  // the node's collect deadline in the cycle
  std::uint32_t bitrate = 1'000'000;
  std::uint64_t seed = 1;
  int watchdog_tpdo_cycles = 50;              // 0: off
  hal::Nanos config_timeout = 5'000'000'000;  // the node must be operational by then
  bool record_bus = true;                     // keep the bus frames (candump log) in memory
  bool record_telemetry = true;
  // Streaming: each telemetry row and each candump line (as bus_log() formats it) is also handed
  // here as it is made, with the virtual time, so that a log on disk grows with the run
  // (lockstep_log_streams.hpp) instead of being written at its end. Only what is recorded is
  // streamed.
  std::function<void(const TelemetryRow&, hal::Nanos)> on_telemetry_row;
  std::function<void(const std::string&, hal::Nanos)> on_bus_line;
  // Time the plant's step with the thread CPU clock (plant_cpu_s): two clock_gettime system
  // calls per sub-step, so off unless asked (it would inflate the loop it measures).
  bool measure_plant_cpu = false;
  // The mechanism rests on its home lock at q0 until all three drives are in operation enabled
  // (without it, the unpowered links fall under gravity during the ~0.2 s of boot and SDO
  // configuration, and the run would start from wherever they fell).
  bool hold_until_enabled = true;
  // An uncalibrated machine (homing_run.hpp): the firmware is not told the encoders' offsets,
  // starts in homing required with this homing configuration, and bring_up() homes it.
  bool offsets_unknown = false;
  model::HomingParameters<double> homing{};
};

class LockstepRunner final : private LockstepFirmware {
 public:
  explicit LockstepRunner(const LockstepOptions& options);
  LockstepRunner(const LockstepRunner&) = delete;
  LockstepRunner& operator=(const LockstepRunner&) = delete;
  ~LockstepRunner();

  // One control period. Throws LockstepStall (watchdog).
  void cycle();
  void run(int cycles) {
    for (int k = 0; k < cycles; ++k) cycle();
  }
  // The firmware's thread stalls for the next `cycles` periods (preempted, as a loaded Linux host
  // or a VM's vCPU does now and then): no SYNC, no control step, no RPDO; the drives hold their
  // last targets and the plant moves on. The node's next cycle comes `cycles` periods late and is
  // told so (missed ticks), as hal::PeriodicTicker tells the Linux port. No telemetry rows for
  // the stalled periods (the firmware logs none).
  void stall_firmware(int cycles) { stall_left_ = cycles; }
  // A drive reboots now (power cycle or watchdog reset: boot-up message, configuration lost,
  // power stage off), as NMT reset node does.
  void reboot_drive(int i) { drive(i).power_on(now()); }
  // The firmware process is replaced by a fresh one (killed and started again): a new node with
  // the same configuration, nothing carried over, frames queued for the old one lost; it starts
  // its master now and must take over the drives as it finds them. The host is new as well.
  void restart_firmware();
  // Runs until `done` holds (checked before each cycle); throws LockstepStall naming `what`
  // after max_cycles.
  void run_until(const std::function<bool()>& done, int max_cycles, const std::string& what);

  // Boot, configuration and enable: returns once the controller is enabled (throws otherwise).
  // With offsets_unknown: boot, configuration and homing, which ends enabled.
  void bring_up();
  // Boot and configuration up to homing required, then the home command until the controller is
  // enabled; throws LockstepStall naming the fault if the homing faults.
  void home();

  app::ControllerNode& node() { return *node_; }
  const app::ControllerNode& node() const { return *node_; }
  // The host's inputs (commands, e-stop, jog stream, overrun) and the replies it got.
  LockstepHost& host() { return *host_; }
  // Test access at the CANopen edge (torque_override.hpp): motor-shaft N*m into the RPDOs.
  void override_torque(const std::array<double, 3>& tau) { override_->set(tau); }
  void clear_override() { override_->clear(); }
  Plant& plant() { return *plant_; }
  epos::Epos4Drive& drive(int i) { return harness_->drive(static_cast<std::size_t>(i)); }
  hal::VirtualBus& bus() { return harness_->bus(); }
  // Another node on the bus (a test's foreign sender, fuzz_host_frames.cpp): its frames take the
  // medium by identifier arbitration like every other node's. Nothing reads what it receives.
  hal::CanBus& add_foreign_node();
  hal::FaultRules& faults() { return faults_; }
  const hal::ManualClock& clock() const { return harness_->clock(); }
  hal::Nanos now() const { return clock().now(); }
  std::uint64_t cycle_index() const { return harness_->cycles(); }
  const LockstepOptions& options() const { return opt_; }
  bool released() const { return mechanism_->released(); }  // the plant left its home lock
  // Wall time of each cycle's control stage (node.finish_cycle: collect, control step, RPDOs, host
  // stage) on this host, in ns, for the first kStepTimeSamples cycles: the loop timing of the
  // report (virtual time stands still inside a sub-step, so the node's own figures read 0 here).
  static constexpr std::size_t kStepTimeSamples = 20'000;
  const std::vector<std::int64_t>& control_stage_ns() const { return stage_ns_; }
  // Thread CPU time spent inside the plant's step (only with options.measure_plant_cpu).
  double plant_cpu_s() const { return mechanism_->cpu_s(); }

  const TelemetryLog& telemetry() const { return telemetry_; }
  // The candump-format log of the bus (formatted from the recorded frames when asked). Each line's
  // stamp is kBusLogEpoch + the frame's arrival in virtual time, so that no stamp has a zero
  // seconds field, which can-utils' log2asc takes for "no start time yet".
  static constexpr hal::Nanos kBusLogEpoch = 1'000'000'000;
  const std::vector<std::string>& bus_log() const;
  // The measured worst cycle: the largest share of one SYNC period, [k * period, (k + 1) * period)
  // by arrival on the medium, that the frames on the wire took (every frame, cyclic, host and
  // event-driven, at the bit length the virtual bus gives it: worst-case stuffing), over the
  // periods in which the controller was moving (start-up SDO bursts and enabling not counted).
  // A fraction of the period (0.7 = 70 %).
  double measured_worst_cycle() const { return worst_load_; }
  // TPDO1 frames of each drive seen on the medium.
  std::uint64_t tpdo_count(int i) const { return tpdo_seen_[static_cast<std::size_t>(i)]; }
  // Per cycle hook, called after finish_cycle (tests inject faults here).
  std::function<void(LockstepRunner&)> on_cycle;

 private:
  // The firmware's side of the harness's period.
  void begin_cycle(hal::Nanos t0) override;
  void finish_cycle(hal::Nanos now) override;
  void on_medium(const hal::CanFrame& f, hal::Nanos now) override;
  void watchdog();
  void count_on_medium(const hal::CanFrame& f);

  LockstepOptions opt_;
  std::unique_ptr<Plant> plant_;
  std::unique_ptr<PlantMechanism> mechanism_;
  std::unique_ptr<LockstepHarness> harness_;
  std::vector<std::int64_t> stage_ns_;
  int stall_left_ = 0;
  std::uint32_t stalled_ = 0;  // periods the last stall skipped, for the node's next cycle
  std::unique_ptr<TorqueOverrideBus> override_;
  app::NodeConfig node_config_{};
  std::unique_ptr<app::ControllerNode> node_;
  std::unique_ptr<LockstepHost> host_;
  hal::FaultRules faults_;
  TelemetryLog telemetry_;
  std::vector<hal::CanFrame> bus_frames_;
  mutable std::vector<std::string> bus_log_;  // bus_frames_[0, bus_log_.size()) formatted
  std::uint64_t window_ = 0;                  // the SYNC period the frames being counted arrived in
  std::uint64_t window_bits_ = 0;
  std::array<bool, 4> moving_{};  // the controller moving in period k (index k % 4)
  double worst_load_ = 0.0;
  std::array<std::uint64_t, 3> tpdo_seen_{};
  std::array<int, 3> tpdo_silent_{};
  bool ever_operational_ = false;
  hal::Nanos config_deadline_ = 0;  // the node (or a restarted one) must be operational by then
};

}  // namespace hip::sim::runner
