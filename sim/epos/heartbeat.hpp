// sim/epos/heartbeat.hpp: heartbeat producer (1017) and consumer (1016) of the drive
// (CiA 301 7.2.8.3.2.2). The consumer watches a node only after its first heartbeat, and reports
// a loss once; it re-arms on the next heartbeat from that node.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "hal/can.hpp"

namespace hip::sim::epos {

class HeartbeatProducer {
 public:
  // period_ms = 0 disables. The first heartbeat is due one period after `now`.
  void configure(std::uint16_t period_ms, hal::Nanos now) noexcept {
    period_ = hal::Nanos{period_ms} * 1'000'000;
    next_ = now + period_;
  }
  // True (once) when a heartbeat is due; the next one is due one period later, on a fixed grid.
  bool due(hal::Nanos now) noexcept {
    if (period_ == 0 || now < next_) return false;
    while (next_ <= now) next_ += period_;
    return true;
  }

 private:
  hal::Nanos period_ = 0;
  hal::Nanos next_ = 0;
};

class HeartbeatConsumer {
 public:
  static constexpr int kSlots = 2;  // 1016:01..02

  // A 1016:xx entry: node id in bits 16..23, time in ms in bits 0..15 (0 or node 0: unused).
  void configure(int slot, std::uint32_t entry) noexcept {
    Slot& s = slots_[static_cast<std::size_t>(slot)];
    s.node = static_cast<std::uint8_t>((entry >> 16) & 0xFF);
    s.time = hal::Nanos{entry & 0xFFFF} * 1'000'000;
    s.active = false;
  }
  void on_heartbeat(std::uint8_t node, hal::Nanos now) noexcept {
    for (Slot& s : slots_) {
      if (s.node == node && s.time > 0 && s.node != 0) {
        s.active = true;
        s.last = now;
      }
    }
  }
  // The node whose heartbeat was lost, once per loss.
  std::optional<std::uint8_t> poll(hal::Nanos now) noexcept {
    for (Slot& s : slots_) {
      if (s.active && now - s.last > s.time) {
        s.active = false;
        return s.node;
      }
    }
    return std::nullopt;
  }
  void reset() noexcept {
    for (Slot& s : slots_) s.active = false;
  }

 private:
  struct Slot {
    std::uint8_t node = 0;
    hal::Nanos time = 0;
    hal::Nanos last = 0;
    bool active = false;
  };
  std::array<Slot, kSlots> slots_{};
};

}  // namespace hip::sim::epos
