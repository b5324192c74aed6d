// hal/virtual/virtual_bus.hpp: the in-process CAN bus of the lockstep simulation and of
// deterministic tests. Any number of endpoints (each a hal::CanBus) share one medium.
//
// Usage:
//   hip::hal::ManualClock clock;                               // virtual time, owned by the runner
//   hip::hal::VirtualBus bus(clock, {.bitrate = 1'000'000});  // 0 = no bit-time model
//   hip::hal::CanBus& master = *bus.open_endpoint();           // nullptr once max_endpoints are
//   open hip::hal::CanBus& drive  = *bus.open_endpoint(); master.send(sync); // drive receives it;
//   master does not (no own echo) clock.advance(55'000);                   // a SYNC takes 55 bits
//   = 55 us at 1 Mbit/s drive.receive(frame, clock.now());       // kFrame, frame.timestamp =
//   arrival time hip::hal::FaultRules faults; faults.add({...}); bus.set_fault_injector(&faults);
//   static_cast<VirtualEndpoint&>(drive).inject_state(BusState::kBusOff);
// By name in one process: hip::hal::open_virtual_bus("virtual:lockstep", clock)
// (virtual_registry.hpp) or hal::open_bus("virtual:lockstep") (hal/open_bus.hpp, real-time clock).
//
// Semantics (chosen to match SocketCAN with default options, where each endpoint is a socket):
// - a frame goes to every other open endpoint whose acceptance filters pass it, never back to
//   its sender (unless receive_own); all receivers see frames in transmit (send-call) order.
//   Identifier arbitration between simultaneous senders is not modelled: the medium is FIFO.
// - receive(out, deadline) never waits: in lockstep, time moves only when the clock's owner
//   moves it. It delivers the earliest frame or error event whose arrival time <= clock.now(),
//   otherwise kTimeout (whatever the deadline).
// - bit-time model (bitrate > 0): frames occupy the medium one after another, each for its
//   length in bits (worst-case stuffing by default, hal/can_bit_time.hpp); a frame arrives at
//   the end of its transmission. An endpoint may have at most tx_queue_frames frames waiting
//   for or on the medium; beyond that send() returns kQueueFull (a controller's tx mailboxes).
// - bus-off/error states are injected per endpoint; a bus-off endpoint cannot send (kBusOff)
//   and receives nothing until it is recovered by inject_state(kErrorActive).
// - receive queues overflow like a controller's FIFO: the new frame is lost and counted.
// - single-threaded: one thread uses the bus and all its endpoints (the lockstep runner).
// - no allocation after construction: rings are sized by VirtualBusConfig.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "hal/can.hpp"
#include "hal/can_bit_time.hpp"
#include "hal/clock.hpp"
#include "hal/virtual/fault_injection.hpp"
#include "hal/virtual/fixed_ring.hpp"

namespace hip::hal {

struct VirtualBusConfig {
  std::size_t max_endpoints = 8;
  std::size_t rx_queue_frames = 256;  // per endpoint: frames received but not yet read
  std::size_t tx_queue_frames = 32;  // per endpoint: frames waiting for the medium (bit-time model)
  std::size_t delayed_frames = 32;   // per endpoint: frames held back by a delay fault
  std::size_t error_events = 8;      // per endpoint: pending error events
  std::uint32_t bitrate = 0;         // bit/s; 0: a frame arrives the instant it is sent
  StuffingModel stuffing = StuffingModel::kWorstCase;
  bool receive_own = false;  // also deliver a frame to its sender (CAN_RAW_RECV_OWN_MSGS)
};

// Counters kept per endpoint; the bus also keeps one set summed over all endpoints.
struct VirtualBusCounters {
  std::uint64_t tx_frames = 0;          // frames accepted by send()
  std::uint64_t tx_rejected = 0;        // send() refused: queue full, bus-off, down, invalid
  std::uint64_t rx_frames = 0;          // frames handed out by receive()
  std::uint64_t rx_filtered = 0;        // frames an endpoint's filters rejected
  std::uint64_t rx_overflow = 0;        // frames lost because a receive queue was full
  std::uint64_t rx_missed_bus_off = 0;  // frames not received because the endpoint was bus-off/down
  std::uint64_t error_events = 0;       // error events handed out by receive()
  std::uint64_t fault_dropped = 0;      // frames dropped by the fault injector (counted per frame)
  std::uint64_t fault_delayed = 0;
  std::uint64_t fault_corrupted = 0;
  std::uint64_t bits = 0;  // bits put on the medium (bus load = bits / bitrate / time)
};

class VirtualBus;

class VirtualEndpoint final : public CanBus {
 public:
  SendStatus send(const CanFrame& frame) noexcept override;
  RecvResult receive(CanFrame& out, Nanos deadline) noexcept override;
  bool set_filters(std::span<const CanFilter> filters) noexcept override;
  BusState state() const noexcept override { return state_; }
  std::string_view name() const noexcept override;

  // Fault injection: puts this node into `state` and queues an ErrorEvent saying so (kDown
  // queues nothing: receive() then returns kDown). kErrorActive recovers from bus-off.
  void inject_state(BusState state, std::uint8_t tx_errors = 0,
                    std::uint8_t rx_errors = 0) noexcept;

  std::size_t index() const noexcept { return index_; }
  bool is_open() const noexcept { return open_; }
  // Frames and error events already arrived (arrival <= now) or still in flight.
  std::size_t pending() const noexcept;
  // Earliest arrival time among pending frames and events (INT64_MAX when there are none).
  Nanos next_arrival() const noexcept;
  const VirtualBusCounters& counters() const noexcept { return counters_; }

  VirtualEndpoint() = default;  // made only by VirtualBus
  VirtualEndpoint(const VirtualEndpoint&) = delete;
  VirtualEndpoint& operator=(const VirtualEndpoint&) = delete;

 private:
  friend class VirtualBus;
  struct Entry {
    CanFrame frame;  // frame.timestamp = arrival time
    std::uint64_t seq = 0;
  };
  struct ErrorEntry {
    ErrorEvent event;
    Nanos arrival = 0;
    std::uint64_t seq = 0;
  };

  void init(VirtualBus* bus, std::size_t index, const VirtualBusConfig& config);
  bool accepts(const CanFrame& frame) const noexcept;
  void deliver(const CanFrame& frame, Nanos arrival, std::uint64_t seq, bool delayed) noexcept;
  void reset() noexcept;

  VirtualBus* bus_ = nullptr;
  std::size_t index_ = 0;
  bool open_ = false;
  BusState state_ = BusState::kErrorActive;
  std::array<CanFilter, kMaxFilters> filters_{};
  std::size_t filter_count_ = 0;
  FixedRing<Entry> rx_;               // arrival times non-decreasing (the medium is FIFO)
  std::unique_ptr<Entry[]> delayed_;  // unordered; small
  std::size_t delayed_count_ = 0;
  std::size_t delayed_capacity_ = 0;
  FixedRing<ErrorEntry> errors_;
  FixedRing<Nanos> tx_pending_;  // end-of-transmission times of own frames in flight
  VirtualBusCounters counters_{};
};

class VirtualBus {
 public:
  // `clock` must outlive the bus. `name` is what endpoints report as name(), e.g. "virtual:x".
  explicit VirtualBus(const Clock& clock, VirtualBusConfig config = {},
                      std::string_view name = "virtual:bus");
  VirtualBus(const VirtualBus&) = delete;
  VirtualBus& operator=(const VirtualBus&) = delete;

  // An unused endpoint (reset: no filters, error-active, empty queues), or nullptr if all
  // max_endpoints are open. close() returns it; a closed endpoint receives nothing.
  VirtualEndpoint* open_endpoint() noexcept;
  void close_endpoint(VirtualEndpoint& endpoint) noexcept;
  VirtualEndpoint& endpoint(std::size_t index) noexcept { return endpoints_[index]; }
  std::size_t open_count() const noexcept;

  // The injector is asked about every frame sent (nullptr: none). Not owned.
  void set_fault_injector(FaultInjector* injector) noexcept { injector_ = injector; }

  const VirtualBusConfig& config() const noexcept { return config_; }
  const VirtualBusCounters& counters() const noexcept { return counters_; }
  const Clock& clock() const noexcept { return clock_; }
  std::string_view name() const noexcept { return name_; }
  // When the medium becomes idle (bit-time model); <= now when idle.
  Nanos medium_busy_until() const noexcept { return busy_until_; }

 private:
  friend class VirtualEndpoint;
  SendStatus transmit(VirtualEndpoint& sender, const CanFrame& frame) noexcept;

  const Clock& clock_;
  VirtualBusConfig config_;
  std::string name_;
  std::unique_ptr<VirtualEndpoint[]> endpoints_;  // max_endpoints, allocated once
  FaultInjector* injector_ = nullptr;
  VirtualBusCounters counters_{};
  Nanos busy_until_ = 0;
  std::uint64_t sequence_ = 0;  // frames and error events, for a total delivery order
};

}  // namespace hip::hal
