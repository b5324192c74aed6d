// sim/bus/arbitration.hpp: identifier arbitration for the lockstep runner's virtual bus.
// hal::VirtualBus is a FIFO medium (hal/virtual/virtual_bus.hpp). A real CAN bus gives the
// medium, each time it falls idle, to the pending frame with the lowest identifier (ISO 11898-1
// bitwise arbitration): that is what keeps a SYNC (0x080) and the TPDO1s (0x18x) ahead of
// event-driven statuswords (0x28x), controlwords (0x30x), SDO and heartbeats, and what bounds
// the TPDOs' latency behind the SYNC. Measured without it (lockstep, paper bring-up): the three
// controlword RPDOs and the statusword TPDOs they trigger pushed the next SYNC 0.2 ms late and
// TPDO1 of node 3 past the 0.5 ms collect deadline three cycles in a row (feedback_missing).
// So every node sends through an ArbitratedPort that holds its frames, and Arbiter::run hands
// the idle medium to the lowest pending identifier (ties: the first queued), frame by frame, at
// the instant it falls idle, moving the ManualClock to that instant. The CANopen tests' rig
// (tests/canopen/lockstep_rig.hpp) arbitrates with it too.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "hal/can.hpp"
#include "hal/clock.hpp"
#include "hal/virtual/virtual_bus.hpp"

namespace hip::sim::bus {

class ArbitratedPort final : public hal::CanBus {
 public:
  explicit ArbitratedPort(hal::VirtualEndpoint& ep) : ep_(ep) { pending_.reserve(64); }
  hal::SendStatus send(const hal::CanFrame& f) noexcept override {
    if (!f.valid()) return hal::SendStatus::kInvalidFrame;
    if (ep_.state() == hal::BusState::kBusOff) return hal::SendStatus::kBusOff;
    if (pending_.size() >= kMaxPending) return hal::SendStatus::kQueueFull;
    pending_.push_back({f, (*seq_)++});
    return hal::SendStatus::kOk;
  }
  hal::RecvResult receive(hal::CanFrame& out, hal::Nanos deadline) noexcept override {
    return ep_.receive(out, deadline);
  }
  bool set_filters(std::span<const hal::CanFilter> f) noexcept override {
    return ep_.set_filters(f);
  }
  hal::BusState state() const noexcept override { return ep_.state(); }
  std::string_view name() const noexcept override { return ep_.name(); }
  hal::VirtualEndpoint& endpoint() noexcept { return ep_; }
  std::size_t pending() const noexcept { return pending_.size(); }

  static constexpr std::size_t kMaxPending = 64;  // like a controller's transmit queue

 private:
  friend class Arbiter;
  struct Pending {
    hal::CanFrame frame;
    std::uint64_t seq;
  };
  hal::VirtualEndpoint& ep_;
  std::vector<Pending> pending_;
  std::uint64_t* seq_ = nullptr;  // the arbiter's counter (ties: first queued)
};

class Arbiter {
 public:
  Arbiter(hal::VirtualBus& bus, hal::ManualClock& clock) : bus_(bus), clock_(clock) {}

  void add(ArbitratedPort& p) {
    p.seq_ = &seq_;
    ports_.push_back(&p);
  }

  // Puts pending frames on the medium whenever it is idle within [from, to).
  void run(hal::Nanos from, hal::Nanos to) {
    hal::Nanos t = from;
    for (;;) {
      t = std::max(t, bus_.medium_busy_until());
      if (t >= to) break;
      ArbitratedPort* best = nullptr;
      std::size_t best_i = 0;
      for (ArbitratedPort* p : ports_) {
        for (std::size_t i = 0; i < p->pending_.size(); ++i) {
          const auto& c = p->pending_[i];
          if (best == nullptr || c.frame.id < best->pending_[best_i].frame.id ||
              (c.frame.id == best->pending_[best_i].frame.id &&
               c.seq < best->pending_[best_i].seq)) {
            best = p;
            best_i = i;
          }
        }
      }
      if (best == nullptr) break;
      clock_.set(t);
      const hal::CanFrame f = best->pending_[best_i].frame;
      best->pending_.erase(best->pending_.begin() + static_cast<std::ptrdiff_t>(best_i));
      if (best->ep_.send(f) != hal::SendStatus::kOk) ++refused_;
    }
  }
  std::uint64_t refused() const noexcept { return refused_; }

 private:
  hal::VirtualBus& bus_;
  hal::ManualClock& clock_;
  std::vector<ArbitratedPort*> ports_;
  std::uint64_t seq_ = 0;
  std::uint64_t refused_ = 0;
};

}  // namespace hip::sim::bus
