// tests/app/node_rig.hpp: the ControllerNode against three emulated EPOS4 drives (sim/epos) with
// the emulator's bare rotors, on the one lockstep loop (sim/runner/lockstep_harness.hpp) in
// virtual time, plus a host endpoint (the harness's tap) that speaks the host protocol.
//
// One control period: begin_cycle at t = k * period (SYNC), then drive steps of 100 us (the
// epos-sim rate: frames that have arrived go to the drives, drives and motors step); at the
// collect offset the node's finish_cycle runs with deadline = now (polling), as the lockstep
// runner calls it. The bus has no bit-time model and no arbitration (frames arrive when sent):
// these tests are about the node's logic, not latency.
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
#include "sim/epos/simple_motor.hpp"
#include "sim/runner/lockstep_harness.hpp"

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

class NodeRig final : private sim::runner::LockstepFirmware {
 public:
  static constexpr hal::Nanos kPeriod = 1'000'000;
  static constexpr hal::Nanos kDriveStep = 100'000;

  explicit NodeRig(const model::Parameters<double>& p = bare_motor_parameters())
      : cfg_(make_node_config(p)),
        rotors_(rotor_params(p)),
        harness_(harness_options(cfg_), rotors_) {
    host_ep_ = &harness_.tap();
    node_ = std::make_unique<ControllerNode>(harness_.firmware_bus(), harness_.clock(), cfg_);
    harness_.attach(*this);
    for (std::size_t i = 0; i < 3; ++i) harness_.power_on(i, harness_.clock().now());
    node_->start(harness_.clock().now());
  }

  // One control period.
  void cycle() { harness_.cycle(); }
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
    for (std::size_t i = 0; i < 3; ++i) {
      if (harness_.drive(i).state() != s) return false;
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
  sim::epos::Epos4Drive& drive(std::size_t i) { return harness_.drive(i); }
  sim::epos::SimpleMotor& motor(std::size_t i) { return rotors_.motor(i); }
  hal::ManualClock& clock() { return harness_.clock(); }
  const NodeConfig& config() const { return cfg_; }
  std::vector<hal::CanFrame>& host_rx() { return host_rx_; }
  // Every frame on the bus but the host's own, stamped with its arrival (while recording).
  std::vector<hal::CanFrame>& bus_rx() { return bus_rx_; }
  std::vector<HostReplyView>& replies() { return replies_; }
  std::uint64_t cycles() const { return harness_.cycles(); }
  // Called with true right before and false right after each node call (allocation counting).
  void (*around_node)(bool inside) = nullptr;
  // Stop collecting host frames (the allocation test: the rig's vectors must not grow).
  void set_recording(bool on) { recording_ = on; }
  // The drive loses its power and logic supply: it neither answers nor sends anything from now on.
  void kill_drive(std::size_t i) { harness_.power_off(i); }

 private:
  static sim::runner::LockstepHarnessOptions harness_options(const NodeConfig& cfg) {
    sim::runner::LockstepHarnessOptions o;
    o.period = kPeriod;
    o.step = kDriveStep;
    o.collect_offset = cfg.collect_offset;
    o.bus.max_endpoints = 6;
    o.bus.rx_queue_frames = 512;
    o.bus.bitrate = 0;
    o.arbitration = false;
    return o;
  }
  static std::array<sim::epos::SimpleMotorParams, 3> rotor_params(
      const model::Parameters<double>& p) {
    std::array<sim::epos::SimpleMotorParams, 3> r{};
    for (std::size_t i = 0; i < 3; ++i) r[i].rotor_inertia = p.drive[i].rotor_inertia;
    return r;
  }

  void begin_cycle(hal::Nanos t0) override {
    if (around_node) around_node(true);
    node_->begin_cycle(t0);
    if (around_node) around_node(false);
  }
  void finish_cycle(hal::Nanos now) override {
    if (around_node) around_node(true);
    node_->finish_cycle(now, now);
    if (around_node) around_node(false);
  }
  void on_medium(const hal::CanFrame& f, hal::Nanos /*now*/) override { read_host(f); }

  void read_host(const hal::CanFrame& f) {
    if (!recording_) return;
    bus_rx_.push_back(f);
    if (f.id < host::id::kReply || f.id > host::id::kStatusRefusals) return;
    host_rx_.push_back(f);
    if (f.id == host::id::kReply) {
      HostReplyView r;
      r.command_id = static_cast<std::uint32_t>(
          host::read_physical(f, host::signal(host::id::kReply, "command_id")));
      r.seq =
          static_cast<std::uint8_t>(host::read_physical(f, host::signal(host::id::kReply, "seq")));
      r.result = static_cast<host::RefusalReason>(
          host::read_physical(f, host::signal(host::id::kReply, "result")));
      r.detail = host::read_raw(f, host::signal(host::id::kReply, "detail"));
      replies_.push_back(r);
    }
  }

  NodeConfig cfg_;
  sim::runner::BareRotors rotors_;
  sim::runner::LockstepHarness harness_;
  hal::VirtualEndpoint* host_ep_ = nullptr;
  std::unique_ptr<ControllerNode> node_;
  std::vector<hal::CanFrame> host_rx_;
  std::vector<hal::CanFrame> bus_rx_;
  std::vector<HostReplyView> replies_;
  bool recording_ = true;
};

}  // namespace hip::app::test
