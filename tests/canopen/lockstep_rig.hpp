// tests/canopen/lockstep_rig.hpp: the controller's CanopenMaster against emulated EPOS4 drives
// (sim/epos) with the emulator's bare rotors, on the one lockstep loop
// (sim/runner/lockstep_harness.hpp): the in-process virtual bus (hal/virtual) with the bit-time
// model at 1 Mbit/s and identifier arbitration, in virtual time. One control period is split into
// drive steps (100 us, epos-sim's 10 kHz): frames that have arrived are handed to the drives, the
// drives and their motors step, and at the collect offset the master collects, takes the targets
// and runs end_cycle. The harness's tap sees every frame on the medium and writes a candump-like
// transcript.
// Arbitration: the virtual bus is a FIFO medium (hal/virtual/virtual_bus.hpp). A real CAN bus
// gives the medium, each time it falls idle, to the pending frame with the lowest identifier
// (ISO 11898-1 arbitration), which is what bounds the TPDOs' latency behind a SYNC; the harness's
// arbiter (sim/bus/arbitration.hpp) does that, frame by frame, at the instant the medium falls
// idle.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "firmware/canopen/canopen_master.hpp"
#include "hal/clock.hpp"
#include "hal/virtual/virtual_bus.hpp"
#include "sim/epos/epos4_drive.hpp"
#include "sim/epos/simple_motor.hpp"
#include "sim/runner/lockstep_harness.hpp"

namespace hip::canopen::test {

struct RigOptions {
  std::size_t drives = 3;
  hal::Nanos period = 1'000'000;
  hal::Nanos drive_step = 100'000;
  hal::Nanos collect_offset = 500'000;  // the collect deadline inside the period
  std::uint32_t bitrate = 1'000'000;
};

// One transcript line: "(ssss.uuuuuu) vbus III#DDDD" (candump -L style, arrival time).
inline std::string transcript_line(const hal::CanFrame& f) {
  char buf[64];
  const long long us = f.timestamp / 1000;
  int n = std::snprintf(buf, sizeof buf, "(%04lld.%06lld) vbus %03X#", us / 1'000'000,
                        us % 1'000'000, static_cast<unsigned>(f.id));
  for (std::size_t i = 0; i < f.len && n + 2 < static_cast<int>(sizeof buf); ++i) {
    n += std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n), "%02X", f.data[i]);
  }
  return std::string(buf, static_cast<std::size_t>(n));
}

class LockstepRig final : private sim::runner::LockstepFirmware {
 public:
  explicit LockstepRig(RigOptions o = {}, MasterConfig mc = default_master_config(3))
      : harness_(harness_options(o), rotors_),
        master_(harness_.firmware_bus(), with_drives(mc, o.drives)) {
    harness_.attach(*this);
    targets_.assign(o.drives, 0.0);
  }

  static MasterConfig default_master_config(std::size_t drives) {
    MasterConfig c{};
    c.drive_count = static_cast<std::uint8_t>(drives);
    for (std::size_t i = 0; i < drives; ++i) c.drives[i].node = static_cast<NodeId>(i + 1);
    return c;
  }

  void power_on() {
    for (std::size_t i = 0; i < harness_.drive_count(); ++i)
      harness_.power_on(i, harness_.clock().now());
    master_.start(harness_.clock().now());
  }

  // One control period starting at cycles_run() * period; what arrived by its end is recorded.
  void cycle() {
    harness_.cycle();
    harness_.clock().set(static_cast<hal::Nanos>(harness_.cycles()) * harness_.options().period);
    harness_.drain_tap();
  }

  // Runs cycles until `done` or `max` cycles; returns true if `done` became true.
  template <typename Pred>
  bool run_until(Pred done, int max) {
    for (int k = 0; k < max; ++k) {
      if (done()) return true;
      cycle();
    }
    return done();
  }

  bool start_up(int max_cycles = 2000) {
    power_on();
    return run_until(
               [&] { return master_.operational() || master_.phase() == MasterPhase::kFailed; },
               max_cycles) &&
           master_.operational();
  }

  // Applies one CiA 402 request to every drive through the per-drive handle the node uses
  // (drive_binding.hpp), e.g. request_all(&canopen::Cia402Drive::quick_stop).
  void request_all(void (canopen::Cia402Drive::*request)(hal::Nanos) noexcept) {
    for (std::size_t i = 0; i < master_.drive_count(); ++i)
      (master_.drive(i).*request)(harness_.clock().now());
  }

  bool enable(int max_cycles = 200) {
    request_all(&canopen::Cia402Drive::enable);
    return run_until([&] { return master_.all_enabled() && all_drives_enabled(); }, max_cycles);
  }

  bool all_drives_enabled() const {
    for (std::size_t i = 0; i < harness_.drive_count(); ++i) {
      if (harness_.drive(i).state() != cia402::State::kOperationEnabled) return false;
    }
    return true;
  }

  void start_recording() { recording_ = true; }
  void stop_recording() { recording_ = false; }
  const std::vector<std::string>& transcript() const { return transcript_; }

  CanopenMaster& master() { return master_; }
  sim::epos::Epos4Drive& drive(std::size_t i) { return harness_.drive(i); }
  sim::epos::SimpleMotor& motor(std::size_t i) { return rotors_.motor(i); }
  hal::VirtualBus& bus() { return harness_.bus(); }
  hal::ManualClock& clock() { return harness_.clock(); }
  std::vector<double>& targets() { return targets_; }
  std::uint64_t cycles_run() const { return harness_.cycles(); }
  std::uint64_t arbitration_refused() const { return harness_.arbitration_refused(); }
  std::function<void(LockstepRig&)>
      on_collect;  // after collect, before end_cycle (the control step)

 private:
  static sim::runner::LockstepHarnessOptions harness_options(const RigOptions& o) {
    sim::runner::LockstepHarnessOptions h;
    h.drives = o.drives;
    h.period = o.period;
    h.step = o.drive_step;
    h.collect_offset = o.collect_offset;
    h.bus.max_endpoints = o.drives + 3;  // master, tap, drives, one spare for tests
    h.bus.bitrate = o.bitrate;
    h.arbitration = true;
    return h;
  }
  static MasterConfig with_drives(MasterConfig c, std::size_t n) {
    c.drive_count = static_cast<std::uint8_t>(n);
    return c;
  }

  void begin_cycle(hal::Nanos t0) override { master_.begin_cycle(t0); }
  void finish_cycle(hal::Nanos now) override {
    master_.collect(now, now);
    if (on_collect) on_collect(*this);
    master_.set_targets(targets_);
    master_.end_cycle(now);
  }
  void on_medium(const hal::CanFrame& f, hal::Nanos /*now*/) override {
    if (recording_) transcript_.push_back(transcript_line(f));
  }

  sim::runner::BareRotors rotors_;
  sim::runner::LockstepHarness harness_;
  CanopenMaster master_;
  std::vector<double> targets_;
  bool recording_ = false;
  std::vector<std::string> transcript_;
};

}  // namespace hip::canopen::test
