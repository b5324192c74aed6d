// tests/canopen/lockstep_rig.hpp: the controller's CanopenMaster against emulated EPOS4 drives
// (sim/epos) on the in-process virtual bus (hal/virtual) with the bit-time model at 1 Mbit/s, in
// lockstep virtual time. One control period is split into drive steps (100 us, epos-sim's
// 10 kHz): frames that have arrived are handed to the drives, the drives and their motors step,
// and at the collect offset the master collects, takes the targets and runs end_cycle. A tap
// endpoint sees every frame on the medium and can write a candump-like transcript.
// Arbitration: the virtual bus is a FIFO medium (hal/virtual/virtual_bus.hpp). A real CAN bus
// gives the medium, each time it falls idle, to the pending frame with the lowest identifier
// (ISO 11898-1 arbitration), which is what bounds the TPDOs' latency behind a SYNC. So every node
// sends through an ArbitratedPort that holds its frames, and the lockstep runner's arbiter
// (sim/bus/arbitration.hpp) hands the idle medium to the lowest pending identifier (ties: first
// queued), frame by frame, at the instant it falls idle.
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
#include "sim/bus/arbitration.hpp"
#include "sim/epos/epos4_drive.hpp"
#include "sim/epos/frame_sink.hpp"
#include "sim/epos/simple_motor.hpp"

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

using sim::bus::ArbitratedPort;

class LockstepRig {
 public:
  explicit LockstepRig(RigOptions o = {}, MasterConfig mc = default_master_config(3))
      : opt_(o),
        bus_(clock_, make_bus_config(o)),
        arbiter_(bus_, clock_),
        master_port_(std::make_unique<ArbitratedPort>(*bus_.open_endpoint())),
        tap_(bus_.open_endpoint()),
        master_(*master_port_, with_drives(mc, o.drives)) {
    arbiter_.add(*master_port_);
    for (std::size_t i = 0; i < o.drives; ++i) {
      drive_ports_.push_back(std::make_unique<ArbitratedPort>(*bus_.open_endpoint()));
      arbiter_.add(*drive_ports_.back());
      sinks_.push_back(std::make_unique<sim::epos::BusSink>(*drive_ports_.back()));
      drives_.push_back(
          std::make_unique<sim::epos::Epos4Drive>(static_cast<NodeId>(i + 1), *sinks_.back()));
      motors_.emplace_back();
    }
    targets_.assign(o.drives, 0.0);
  }

  static MasterConfig default_master_config(std::size_t drives) {
    MasterConfig c{};
    c.drive_count = static_cast<std::uint8_t>(drives);
    for (std::size_t i = 0; i < drives; ++i) c.drives[i].node = static_cast<NodeId>(i + 1);
    return c;
  }

  void power_on() {
    for (auto& d : drives_) d->power_on(clock_.now());
    master_.start(clock_.now());
  }

  // One control period starting at cycle_ * period.
  void cycle() {
    const hal::Nanos t0 = static_cast<hal::Nanos>(cycle_) * opt_.period;
    clock_.set(t0);
    master_.begin_cycle(t0);
    for (hal::Nanos sub = 0; sub < opt_.period; sub += opt_.drive_step) {
      const hal::Nanos now = t0 + sub;
      clock_.set(now);
      step_drives(now);
      if (sub == opt_.collect_offset) {
        master_.collect(now, now);
        if (on_collect) on_collect(*this);
        master_.set_targets(targets_);
        master_.end_cycle(now);
      }
      arbiter_.run(now, now + opt_.drive_step);
      record(now);
    }
    ++cycle_;
    clock_.set(static_cast<hal::Nanos>(cycle_) * opt_.period);
    record(clock_.now());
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
      (master_.drive(i).*request)(clock_.now());
  }

  bool enable(int max_cycles = 200) {
    request_all(&canopen::Cia402Drive::enable);
    return run_until([&] { return master_.all_enabled() && all_drives_enabled(); }, max_cycles);
  }

  bool all_drives_enabled() const {
    for (const auto& d : drives_) {
      if (d->state() != cia402::State::kOperationEnabled) return false;
    }
    return true;
  }

  void start_recording() { recording_ = true; }
  void stop_recording() { recording_ = false; }
  const std::vector<std::string>& transcript() const { return transcript_; }

  CanopenMaster& master() { return master_; }
  sim::epos::Epos4Drive& drive(std::size_t i) { return *drives_[i]; }
  sim::epos::SimpleMotor& motor(std::size_t i) { return motors_[i]; }
  hal::VirtualBus& bus() { return bus_; }
  hal::ManualClock& clock() { return clock_; }
  std::vector<double>& targets() { return targets_; }
  std::uint64_t cycles_run() const { return cycle_; }
  std::uint64_t arbitration_refused() const { return arbiter_.refused(); }
  std::function<void(LockstepRig&)>
      on_collect;  // after collect, before end_cycle (the control step)

 private:
  static hal::VirtualBusConfig make_bus_config(const RigOptions& o) {
    hal::VirtualBusConfig c{};
    c.max_endpoints = o.drives + 3;  // master, tap, drives, one spare for tests
    c.bitrate = o.bitrate;
    return c;
  }
  static MasterConfig with_drives(MasterConfig c, std::size_t n) {
    c.drive_count = static_cast<std::uint8_t>(n);
    return c;
  }

  void step_drives(hal::Nanos now) {
    const double dt = static_cast<double>(opt_.drive_step) * 1e-9;
    // All drives get their frames before any drive steps: the TPDOs a SYNC triggers are then
    // queued before the drives' step-time frames (heartbeats, event TPDOs). The virtual bus is
    // FIFO, without identifier arbitration; on a real bus 0x18x wins over 0x28x and 0x70x anyway.
    for (std::size_t i = 0; i < drives_.size(); ++i) {
      hal::CanFrame f{};
      while (drive_ports_[i]->receive(f, now).status == hal::RecvStatus::kFrame) {
        drives_[i]->on_frame(f, now);
      }
    }
    for (std::size_t i = 0; i < drives_.size(); ++i) {
      motors_[i].set_counts_per_turn(drives_[i]->encoder_counts_per_turn());
      const sim::MotorCommand cmd = drives_[i]->step(now, opt_.drive_step, motors_[i].feedback());
      motors_[i].advance(cmd, dt);
    }
  }

  void record(hal::Nanos now) {
    hal::CanFrame f{};
    while (tap_->receive(f, now).status == hal::RecvStatus::kFrame) {
      if (recording_) transcript_.push_back(transcript_line(f));
    }
  }

  RigOptions opt_;
  hal::ManualClock clock_;
  hal::VirtualBus bus_;
  sim::bus::Arbiter arbiter_;
  std::unique_ptr<ArbitratedPort> master_port_;
  hal::VirtualEndpoint* tap_;
  CanopenMaster master_;
  std::vector<std::unique_ptr<ArbitratedPort>> drive_ports_;
  std::vector<std::unique_ptr<sim::epos::BusSink>> sinks_;
  std::vector<std::unique_ptr<sim::epos::Epos4Drive>> drives_;
  std::vector<sim::epos::SimpleMotor> motors_;
  std::vector<double> targets_;
  std::uint64_t cycle_ = 0;
  bool recording_ = false;
  std::vector<std::string> transcript_;
};

}  // namespace hip::canopen::test
