// tests/app/node_rig.hpp: the ControllerNode against three emulated EPOS4 drives (sim/epos) with
// the emulator's SimpleMotor on the in-process virtual bus (hal/virtual), in lockstep virtual
// time under a ManualClock, plus a host endpoint that speaks the host protocol.
//
// One control period: begin_cycle at t = k * period (SYNC), then drive steps of 100 us (the
// epos-sim rate: frames that have arrived go to the drives, drives and motors step); at the
// collect offset the node's finish_cycle runs with deadline = now (polling), as a lockstep
// runner calls it. The bus has no bit-time model (frames arrive when sent): these tests are
// about the node's logic, not latency.
//
// Mechanism: none. The motors are the emulator's bare rotors, so the model the controller gets
// is the paper's with every body's mass and inertia scaled by 1e-6 (bare_motor_parameters):
// the gains the core derives then fit a rotor alone, and the feedforward has no gravity to
// cancel; its friction is the SimpleMotor's (viscous, no Coulomb). Closed-loop tracking on the real
// plant is the runner's test, not this one.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "firmware/app/controller_node.hpp"
#include "firmware/app/host_command_map.hpp"
#include "firmware/app/host_frame_check.hpp"
#include "firmware/app/host_protocol.hpp"
#include "firmware/model/default_parameters.hpp"
#include "firmware/model/mass_properties.hpp"
#include "hal/clock.hpp"
#include "hal/virtual/virtual_bus.hpp"
#include "sim/epos/epos4_drive.hpp"
#include "sim/epos/frame_sink.hpp"
#include "sim/epos/simple_motor.hpp"

namespace hip::app::test {

inline model::Parameters<double> bare_motor_parameters() {
  model::Parameters<double> p = model::default_parameters<double>();
  auto scale = [](model::RigidBody<double>& b) { model::scale_mass(b, 1e-6); };
  for (auto& b : p.proximal) scale(b);
  for (auto& b : p.distal) scale(b);
  scale(p.platform);
  // The SimpleMotor's friction: viscous only (its no-load current as b = kt I0 / w0), no Coulomb.
  const sim::epos::SimpleMotorParams motor{};
  for (auto& d : p.drive) {
    d.coulomb = 0;
    d.viscous = motor.viscous;
  }
  return p;
}

struct HostReplyView {
  std::uint32_t command_id = 0;
  std::uint8_t seq = 0;
  host::RefusalReason result = host::RefusalReason::kAccepted;
  std::uint32_t detail = 0;
  std::uint8_t control_refusal() const { return static_cast<std::uint8_t>(detail & 0xFF); }
  std::uint8_t fault() const { return static_cast<std::uint8_t>((detail >> 8) & 0xFF); }
  std::uint8_t signal() const { return static_cast<std::uint8_t>((detail >> 16) & 0xFF); }
};

class NodeRig {
 public:
  static constexpr hal::Nanos kPeriod = 1'000'000;
  static constexpr hal::Nanos kDriveStep = 100'000;

  explicit NodeRig(const model::Parameters<double>& p = bare_motor_parameters())
      : cfg_(make_node_config(p)), bus_(clock_, bus_config()) {
    node_ep_ = bus_.open_endpoint();
    host_ep_ = bus_.open_endpoint();
    node_ = std::make_unique<ControllerNode>(*node_ep_, clock_, cfg_);
    for (std::size_t i = 0; i < 3; ++i) {
      drive_ep_[i] = bus_.open_endpoint();
      sinks_[i] = std::make_unique<sim::epos::BusSink>(*drive_ep_[i]);
      drives_[i] =
          std::make_unique<sim::epos::Epos4Drive>(static_cast<canopen::NodeId>(i + 1), *sinks_[i]);
      sim::epos::SimpleMotorParams mp;
      mp.rotor_inertia = p.drive[i].rotor_inertia;
      motors_[i] = sim::epos::SimpleMotor(mp);
    }
    for (auto& d : drives_) d->power_on(clock_.now());
    node_->start(clock_.now());
  }

  // One control period.
  void cycle() {
    const hal::Nanos t0 = static_cast<hal::Nanos>(cycles_) * kPeriod;
    clock_.set(t0);
    if (around_node) around_node(true);
    node_->begin_cycle(t0);
    if (around_node) around_node(false);
    for (hal::Nanos sub = 0; sub < kPeriod; sub += kDriveStep) {
      const hal::Nanos now = t0 + sub;
      clock_.set(now);
      step_drives(now);
      if (sub == cfg_.collect_offset) {
        if (around_node) around_node(true);
        node_->finish_cycle(now, now);
        if (around_node) around_node(false);
      }
      read_host(now);
    }
    ++cycles_;
  }
  void run(int n) {
    for (int k = 0; k < n; ++k) cycle();
  }
  template <typename Pred>
  bool run_until(Pred done, int max) {
    for (int k = 0; k < max; ++k) {
      if (done()) return true;
      cycle();
    }
    return done();
  }

  bool start_up(int max = 3000) {
    return run_until([&] { return node_->controller().mode() == control::Mode::kReady; }, max);
  }
  bool drives_in(canopen::cia402::State s) const {
    for (const auto& d : drives_) {
      if (d->state() != s) return false;
    }
    return true;
  }

  // ---- host side ----
  // Sends with the check byte set (host_frame_check.hpp); send_raw sends the frame as it is.
  void send(hal::CanFrame f) {
    host::seal(f);
    (void)host_ep_->send(f);
  }
  void send_raw(const hal::CanFrame& f) { (void)host_ep_->send(f); }
  hal::CanFrame frame(std::uint32_t id) const { return host::make_frame(*host::find_message(id)); }
  void set(hal::CanFrame& f, std::string_view sig, double v) const {
    const host::Message* m = host::find_message(f.id);
    const host::Signal* s = m ? host::find_signal(*m, sig) : nullptr;
    if (s == nullptr)
      throw std::logic_error("node rig: no signal '" + std::string(sig) + "' in this frame");
    host::write_physical(f, *s, v);
  }
  void command(host::Command c, std::uint8_t seq, std::uint16_t arg = 0) {
    hal::CanFrame f = frame(host::id::kCommand);
    set(f, "command", static_cast<double>(c));
    set(f, "seq", seq);
    set(f, "arg", arg);
    send(f);
  }
  // A duration > 0 goes first as the move duration command, with seq + 128 (its reply is not
  // awaited).
  void move(double a, double b, double g, std::uint8_t seq, double duration = 0) {
    if (duration > 0)
      command(host::Command::kMoveDuration, static_cast<std::uint8_t>(seq + 128),
              static_cast<std::uint16_t>(std::lround(duration * 1e3)));
    hal::CanFrame f = frame(host::id::kMove);
    set(f, "alpha", a);
    set(f, "beta", b);
    set(f, "gamma", g);
    set(f, "seq", seq);
    send(f);
  }
  void jog(control::JogFrame frame_kind, double r1, double r2, double r3, std::uint8_t seq) {
    hal::CanFrame f = frame(host::jog_id(frame_kind));
    set(f, "seq", seq);
    set(f, "rate1", r1);
    set(f, "rate2", r2);
    set(f, "rate3", r3);
    send(f);
  }
  void gain(std::uint8_t axis, host::Gain g, float value, std::uint8_t seq) {
    hal::CanFrame f = frame(host::id::kGain);
    set(f, "axis", axis);
    set(f, "gain", static_cast<double>(g));
    set(f, "value", value);
    set(f, "seq", seq);
    send(f);
  }

  // The reply to (id, seq), waiting up to `max` cycles; false if none came.
  bool await_reply(std::uint32_t id, std::uint8_t seq, HostReplyView& out, int max = 200) {
    for (int k = 0; k <= max; ++k) {
      for (const HostReplyView& r : replies_) {
        if (r.command_id == id && r.seq == seq) {
          out = r;
          return true;
        }
      }
      if (k < max) cycle();
    }
    return false;
  }

  ControllerNode& node() { return *node_; }
  sim::epos::Epos4Drive& drive(std::size_t i) { return *drives_[i]; }
  sim::epos::SimpleMotor& motor(std::size_t i) { return motors_[i]; }
  hal::ManualClock& clock() { return clock_; }
  const NodeConfig& config() const { return cfg_; }
  std::vector<hal::CanFrame>& host_rx() { return host_rx_; }
  // Every frame on the bus but the host's own, stamped with its arrival (while recording).
  std::vector<hal::CanFrame>& bus_rx() { return bus_rx_; }
  std::vector<HostReplyView>& replies() { return replies_; }
  std::uint64_t cycles() const { return cycles_; }
  // Called with true right before and false right after each node call (allocation counting).
  void (*around_node)(bool inside) = nullptr;
  // Stop collecting host frames (the allocation test: the rig's vectors must not grow).
  void set_recording(bool on) { recording_ = on; }
  // The drive loses its power and logic supply: it neither answers nor sends anything from now on.
  void kill_drive(std::size_t i) { dead_[i] = true; }

 private:
  static hal::VirtualBusConfig bus_config() {
    hal::VirtualBusConfig c{};
    c.max_endpoints = 6;
    c.rx_queue_frames = 512;
    c.bitrate = 0;
    return c;
  }

  void step_drives(hal::Nanos now) {
    for (std::size_t i = 0; i < 3; ++i) {
      hal::CanFrame f{};
      while (drive_ep_[i]->receive(f, now).status == hal::RecvStatus::kFrame)
        if (!dead_[i]) drives_[i]->on_frame(f, now);
    }
    for (std::size_t i = 0; i < 3; ++i) {
      if (dead_[i]) continue;
      motors_[i].set_counts_per_turn(drives_[i]->encoder_counts_per_turn());
      const sim::MotorCommand cmd = drives_[i]->step(now, kDriveStep, motors_[i].feedback());
      motors_[i].advance(cmd, static_cast<double>(kDriveStep) * 1e-9);
    }
  }

  void read_host(hal::Nanos now) {
    hal::CanFrame f{};
    while (host_ep_->receive(f, now).status == hal::RecvStatus::kFrame) {
      if (!recording_) continue;
      bus_rx_.push_back(f);
      if (f.id < host::id::kReply || f.id > host::id::kStatusRefusals) continue;
      host_rx_.push_back(f);
      if (f.id == host::id::kReply) {
        HostReplyView r;
        r.command_id = static_cast<std::uint32_t>(
            host::read_physical(f, host::signal(host::id::kReply, "command_id")));
        r.seq = static_cast<std::uint8_t>(
            host::read_physical(f, host::signal(host::id::kReply, "seq")));
        r.result = static_cast<host::RefusalReason>(
            host::read_physical(f, host::signal(host::id::kReply, "result")));
        r.detail = host::read_raw(f, host::signal(host::id::kReply, "detail"));
        replies_.push_back(r);
      }
    }
  }

  NodeConfig cfg_;
  hal::ManualClock clock_;
  hal::VirtualBus bus_;
  hal::VirtualEndpoint* node_ep_ = nullptr;
  hal::VirtualEndpoint* host_ep_ = nullptr;
  std::unique_ptr<ControllerNode> node_;
  std::array<hal::VirtualEndpoint*, 3> drive_ep_{};
  std::array<std::unique_ptr<sim::epos::BusSink>, 3> sinks_;
  std::array<std::unique_ptr<sim::epos::Epos4Drive>, 3> drives_;
  std::array<sim::epos::SimpleMotor, 3> motors_;
  std::uint64_t cycles_ = 0;
  std::vector<hal::CanFrame> host_rx_;
  std::vector<hal::CanFrame> bus_rx_;
  std::vector<HostReplyView> replies_;
  bool recording_ = true;
  std::array<bool, 3> dead_{};
};

}  // namespace hip::app::test
