// sim/runner/lockstep_harness.cpp: see lockstep_harness.hpp.
#include "sim/runner/lockstep_harness.hpp"

#include "firmware/canopen/cia301.hpp"

namespace hip::sim::runner {

LockstepHarness::LockstepHarness(const LockstepHarnessOptions& options,
                                 LockstepMechanism& mechanism)
    : opt_(options), mechanism_(mechanism) {
  if (opt_.drives < 1 || opt_.drives > 3)
    throw std::invalid_argument("lockstep: one to three drives");
  if (opt_.step <= 0 || opt_.period <= 0 || opt_.period % opt_.step != 0)
    throw std::invalid_argument("lockstep: the period must split into whole sub-steps");
  if (opt_.collect_offset <= 0 || opt_.collect_offset >= opt_.period ||
      opt_.collect_offset % opt_.step != 0)
    throw std::invalid_argument(
        "lockstep: the collect offset must be a sub-step inside the period");
  bus_ = std::make_unique<hal::VirtualBus>(clock_, opt_.bus, opt_.bus_name);
  firmware_ep_ = bus_->open_endpoint();
  for (std::size_t i = 0; i < opt_.drives; ++i) drive_ep_.push_back(bus_->open_endpoint());
  tap_ = bus_->open_endpoint();
  if (firmware_ep_ == nullptr || tap_ == nullptr)
    throw std::invalid_argument("lockstep: the virtual bus has too few endpoints");
  if (opt_.arbitration) {
    arbiter_ = std::make_unique<bus::Arbiter>(*bus_, clock_);
    firmware_port_ = std::make_unique<bus::ArbitratedPort>(*firmware_ep_);
    arbiter_->add(*firmware_port_);
  }
  for (std::size_t i = 0; i < opt_.drives; ++i) {
    hal::CanBus* out = drive_ep_[i];
    if (arbiter_) {
      node_ports_.push_back(std::make_unique<bus::ArbitratedPort>(*drive_ep_[i]));
      arbiter_->add(*node_ports_.back());
      out = node_ports_.back().get();
    }
    sinks_.push_back(std::make_unique<epos::BusSink>(*out));
    drives_.push_back(std::make_unique<epos::Epos4Drive>(static_cast<canopen::NodeId>(i + 1),
                                                         *sinks_[i], opt_.drive_config[i]));
  }
}

hal::CanBus& LockstepHarness::firmware_bus() {
  if (firmware_port_) return *firmware_port_;
  return *firmware_ep_;
}

hal::CanBus& LockstepHarness::add_node() {
  hal::VirtualEndpoint* ep = bus_->open_endpoint();
  if (ep == nullptr)
    throw std::runtime_error("lockstep: no endpoint left on the virtual bus for another node");
  if (!arbiter_) return *ep;
  node_ports_.push_back(std::make_unique<bus::ArbitratedPort>(*ep));
  arbiter_->add(*node_ports_.back());
  return *node_ports_.back();
}

void LockstepHarness::power_on(std::size_t i, hal::Nanos now) {
  drives_[i]->power_on(now);
  powered_[i] = true;
}

DriveSet LockstepHarness::powered_drives() {
  DriveSet d{};
  for (std::size_t i = 0; i < drives_.size(); ++i)
    if (powered_[i]) d[i] = drives_[i].get();
  return d;
}

void LockstepHarness::cycle(bool firmware_runs) {
  const hal::Nanos t0 = static_cast<hal::Nanos>(k_) * opt_.period;
  clock_.set(t0);
  if (firmware_runs && firmware_ != nullptr) firmware_->begin_cycle(t0);
  for (hal::Nanos sub = 0; sub < opt_.period; sub += opt_.step)
    substep(t0 + sub, firmware_runs && sub == opt_.collect_offset);
  ++k_;
}

void LockstepHarness::substep(hal::Nanos now, bool collect) {
  clock_.set(now);
  for (std::size_t i = 0; i < drives_.size(); ++i)
    if (!powered_[i] && now >= opt_.power_on_at[i]) power_on(i, now);
  deliver(now);
  std::array<MotorCommand, 3> cmd{};
  for (std::size_t i = 0; i < drives_.size(); ++i)
    if (powered_[i]) cmd[i] = drives_[i]->step(now, opt_.step, mechanism_.feedback(i, *drives_[i]));
  mechanism_.advance(now, opt_.step, cmd, powered_drives());
  if (collect && firmware_ != nullptr) firmware_->finish_cycle(now);
  if (arbiter_) {
    arbiter_->run(now, now + opt_.step);
    clock_.set(now);
  }
  drain_tap();
}

// Each drive's queue in turn; the mechanism hears of a SYNC when the first drive's queue reaches
// it (every drive receives a frame in the same sub-step).
void LockstepHarness::deliver(hal::Nanos now) {
  bool sync_seen = false;
  hal::CanFrame f;
  for (std::size_t i = 0; i < drives_.size(); ++i) {
    while (drive_ep_[i]->receive(f, now).status == hal::RecvStatus::kFrame) {
      if (f.id == canopen::cob::kSync && !f.rtr && !sync_seen) {
        sync_seen = true;
        mechanism_.sync_arrived(powered_drives());
      }
      if (powered_[i]) drives_[i]->on_frame(f, now);
    }
  }
  if (sync_seen) mechanism_.sync_answered();
}

void LockstepHarness::drain_tap() {
  const hal::Nanos now = clock_.now();
  hal::CanFrame f;
  while (tap_->receive(f, now).status == hal::RecvStatus::kFrame)
    if (firmware_ != nullptr) firmware_->on_medium(f, now);
}

}  // namespace hip::sim::runner
