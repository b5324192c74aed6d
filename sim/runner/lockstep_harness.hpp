// sim/runner/lockstep_harness.hpp: the one lockstep co-simulation loop. One thread, virtual time
// (hal::ManualClock): a firmware side (the controller node, or the CANopen master alone), the
// in-process CAN bus (hal/virtual: with or without its bit-time model, with or without
// identifier arbitration, sim/bus/arbitration.hpp), up to three emulated EPOS4 drives (sim/epos)
// and what their motor outputs are wired to (LockstepMechanism: the Simbody plant,
// plant_mechanism.hpp, or bare rotors, BareRotors below) advance together. The lockstep runner
// (lockstep_runner.hpp), the node's tests (tests/app/node_rig.hpp) and the CANopen master's tests
// (tests/canopen/lockstep_rig.hpp) are this loop with their own firmware side and options.
//
// One period k: t0 = k * period, the firmware's begin_cycle(t0) (it sends SYNC), then sub-steps
// of `step` (0.1 ms, the drives' and epos-sim's exchange rate), each at its own `now`:
//   1. drives whose power-on instant has come are powered
//   2. every frame that has arrived by `now` goes to the drives (each drive its own queue, in
//      arrival order); at a SYNC's arrival the mechanism is told before the first drive gets it
//      and after the last (the plant's exchange instant, sync_exchange.hpp), once per sub-step
//   3. each powered drive steps with the mechanism's feedback at `now`; the mechanism advances
//      `step` under their commands
//   4. at the collect offset: the firmware's finish_cycle(now) (collect, control, RPDOs, host)
//   5. with arbitration, the pending frames take the idle medium in [now, now + step), lowest
//      identifier first; the clock comes back to `now`
//   6. every frame that has arrived at the tap by `now` goes to on_medium
// Why one order serves all three users: a frame sent in a sub-step reaches no receiver in that
// sub-step unless the bus has neither bit time nor arbitration (the node's tests), and there
// stages 2-4 are the order those tests were written against (the drives answer, then the node
// collects). With arbitration every send waits for stage 5, so stages 1-4 commute: the drives'
// and the node's frames only meet in the arbiter, where distinct identifiers decide. The
// mechanism reads nothing from the bus, so where it advances among 3-6 is free.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "hal/can.hpp"
#include "hal/clock.hpp"
#include "hal/virtual/virtual_bus.hpp"
#include "sim/bus/arbitration.hpp"
#include "sim/epos/epos4_drive.hpp"
#include "sim/epos/frame_sink.hpp"
#include "sim/epos/motor_seam.hpp"
#include "sim/epos/simple_motor.hpp"

namespace hip::sim::runner {

// The loop cannot go on (a drive silent, the plant failing, a condition never reached): one line.
class LockstepStall : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The drives' powered drives, by axis; nullptr where a drive is absent or without power.
using DriveSet = std::array<epos::Epos4Drive*, 3>;

// What the drives' motor outputs and encoder inputs are wired to.
class LockstepMechanism {
 public:
  virtual ~LockstepMechanism() = default;
  // The motor of `axis` as its drive senses it now.
  virtual MotorFeedback feedback(std::size_t axis, const epos::Epos4Drive& drive) = 0;
  // All drives have stepped: advance dt under their commands (zero for an unpowered drive).
  virtual void advance(hal::Nanos now, hal::Nanos dt, const std::array<MotorCommand, 3>& commands,
                       const DriveSet& drives) = 0;
  // A SYNC has arrived, before any drive is handed it; answered: every drive has had it.
  virtual void sync_arrived(const DriveSet& /*drives*/) {}
  virtual void sync_answered() {}
};

// The emulator's bare rotors (epos::SimpleMotor), one per drive, each at its drive's encoder
// resolution. No SYNC exchange: a drive latches the feedback of its last step, as epos-sim's does.
class BareRotors final : public LockstepMechanism {
 public:
  explicit BareRotors(const std::array<epos::SimpleMotorParams, 3>& p = {})
      : motors_{epos::SimpleMotor(p[0]), epos::SimpleMotor(p[1]), epos::SimpleMotor(p[2])} {}
  MotorFeedback feedback(std::size_t axis, const epos::Epos4Drive& drive) override {
    motors_[axis].set_counts_per_turn(drive.encoder_counts_per_turn());
    return motors_[axis].feedback();
  }
  void advance(hal::Nanos /*now*/, hal::Nanos dt, const std::array<MotorCommand, 3>& commands,
               const DriveSet& drives) override {
    for (std::size_t i = 0; i < 3; ++i)
      if (drives[i] != nullptr) motors_[i].advance(commands[i], static_cast<double>(dt) * 1e-9);
  }
  epos::SimpleMotor& motor(std::size_t axis) { return motors_[axis]; }

 private:
  std::array<epos::SimpleMotor, 3> motors_;
};

// The firmware's side of each period, and what the tap sees.
class LockstepFirmware {
 public:
  virtual void begin_cycle(hal::Nanos t0) = 0;
  virtual void finish_cycle(hal::Nanos now) = 0;
  virtual void on_medium(const hal::CanFrame& /*frame*/, hal::Nanos /*now*/) {}

 protected:
  ~LockstepFirmware() = default;
};

struct LockstepHarnessOptions {
  std::size_t drives = 3;  // nodes 1..drives
  hal::Nanos period = 1'000'000;
  hal::Nanos step = 100'000;            // drive/mechanism exchanges
  hal::Nanos collect_offset = 500'000;  // the firmware's finish_cycle in the period
  hal::VirtualBusConfig bus{};          // bitrate 0: a frame arrives the instant it is sent
  std::string bus_name = "virtual:bus";
  bool arbitration = true;  // every node sends through an ArbitratedPort
  std::array<epos::DriveConfig, 3> drive_config{};
  // When each drive is powered by the loop itself; kNever: only by power_on().
  static constexpr hal::Nanos kNever = std::numeric_limits<hal::Nanos>::max();
  std::array<hal::Nanos, 3> power_on_at{kNever, kNever, kNever};
};

class LockstepHarness {
 public:
  // The mechanism must outlive the harness.
  LockstepHarness(const LockstepHarnessOptions& options, LockstepMechanism& mechanism);
  LockstepHarness(const LockstepHarness&) = delete;
  LockstepHarness& operator=(const LockstepHarness&) = delete;

  void attach(LockstepFirmware& firmware) { firmware_ = &firmware; }
  // One period. firmware_runs false: the firmware's thread does not run (no begin, no finish);
  // the drives and the mechanism go on. The clock is left at the last sub-step.
  void cycle(bool firmware_runs = true);
  // Hands what has arrived at the tap by now to on_medium.
  void drain_tap();

  // The firmware's bus (through its arbitrated port when arbitration is on).
  hal::CanBus& firmware_bus();
  // The tap endpoint: sees every frame on the medium; without arbitration it may also send.
  hal::VirtualEndpoint& tap() { return *tap_; }
  // Another node on the bus: its frames take the medium like every other node's.
  hal::CanBus& add_node();

  // Power on a drive (boot-up), or take its power and logic supply: it neither answers nor sends.
  void power_on(std::size_t i, hal::Nanos now);
  void power_off(std::size_t i) { powered_[i] = false; }
  bool powered(std::size_t i) const { return powered_[i]; }
  DriveSet powered_drives();

  epos::Epos4Drive& drive(std::size_t i) { return *drives_[i]; }
  const epos::Epos4Drive& drive(std::size_t i) const { return *drives_[i]; }
  std::size_t drive_count() const { return drives_.size(); }
  hal::VirtualBus& bus() { return *bus_; }
  hal::ManualClock& clock() { return clock_; }
  const hal::ManualClock& clock() const { return clock_; }
  std::uint64_t cycles() const { return k_; }
  std::uint64_t arbitration_refused() const { return arbiter_ ? arbiter_->refused() : 0; }
  const LockstepHarnessOptions& options() const { return opt_; }

 private:
  void substep(hal::Nanos now, bool collect);
  void deliver(hal::Nanos now);

  LockstepHarnessOptions opt_;
  LockstepMechanism& mechanism_;
  LockstepFirmware* firmware_ = nullptr;
  hal::ManualClock clock_;
  std::unique_ptr<hal::VirtualBus> bus_;
  hal::VirtualEndpoint* firmware_ep_ = nullptr;
  hal::VirtualEndpoint* tap_ = nullptr;
  std::unique_ptr<bus::Arbiter> arbiter_;  // with arbitration: every sender has a port
  std::unique_ptr<bus::ArbitratedPort> firmware_port_;
  std::vector<std::unique_ptr<bus::ArbitratedPort>> node_ports_;  // drives, then added nodes
  std::vector<hal::VirtualEndpoint*> drive_ep_;
  std::vector<std::unique_ptr<epos::BusSink>> sinks_;
  std::vector<std::unique_ptr<epos::Epos4Drive>> drives_;
  std::array<bool, 3> powered_{};
  std::uint64_t k_ = 0;
};

}  // namespace hip::sim::runner
