// hal/virtual/virtual_bus.cpp: delivery, bit-time model, filters, faults and counters of the
// in-process bus (semantics in the header).
#include "hal/virtual/virtual_bus.hpp"

#include <algorithm>
#include <limits>

namespace hip::hal {

namespace {

// The frame as a receiver sees it: only the bytes on the wire, the rest zero, so every
// backend hands out identical frames (an RTR frame carries no data field).
CanFrame wire_copy(const CanFrame& in) noexcept {
  CanFrame f;
  f.id = in.id;
  f.extended = in.extended;
  f.rtr = in.rtr;
  f.len = in.len;
  if (!in.rtr) std::copy_n(in.data.begin(), in.len, f.data.begin());
  return f;
}

}  // namespace

// ---- VirtualEndpoint -------------------------------------------------------------------------

void VirtualEndpoint::init(VirtualBus* bus, std::size_t index, const VirtualBusConfig& config) {
  bus_ = bus;
  index_ = index;
  rx_ = FixedRing<Entry>(config.rx_queue_frames);
  delayed_capacity_ = config.delayed_frames;
  delayed_ = delayed_capacity_ ? std::make_unique<Entry[]>(delayed_capacity_) : nullptr;
  errors_ = FixedRing<ErrorEntry>(config.error_events);
  tx_pending_ = FixedRing<Nanos>(config.tx_queue_frames);
}

void VirtualEndpoint::reset() noexcept {
  state_ = BusState::kErrorActive;
  filter_count_ = 0;
  rx_.clear();
  delayed_count_ = 0;
  errors_.clear();
  tx_pending_.clear();
  counters_ = {};
}

std::string_view VirtualEndpoint::name() const noexcept { return bus_ ? bus_->name() : ""; }

bool VirtualEndpoint::set_filters(std::span<const CanFilter> filters) noexcept {
  if (filters.size() > kMaxFilters) return false;
  std::copy(filters.begin(), filters.end(), filters_.begin());
  filter_count_ = filters.size();
  return true;
}

bool VirtualEndpoint::accepts(const CanFrame& frame) const noexcept {
  if (filter_count_ == 0) return true;
  for (std::size_t i = 0; i < filter_count_; ++i) {
    if (filter_matches(filters_[i], frame)) return true;
  }
  return false;
}

std::size_t VirtualEndpoint::pending() const noexcept {
  return rx_.size() + delayed_count_ + errors_.size();
}

Nanos VirtualEndpoint::next_arrival() const noexcept {
  Nanos t = std::numeric_limits<Nanos>::max();
  if (!errors_.empty()) t = std::min(t, errors_.front().arrival);
  if (!rx_.empty()) t = std::min(t, rx_.front().frame.timestamp);
  for (std::size_t i = 0; i < delayed_count_; ++i) t = std::min(t, delayed_[i].frame.timestamp);
  return t;
}

SendStatus VirtualEndpoint::send(const CanFrame& frame) noexcept {
  if (!open_ || bus_ == nullptr) return SendStatus::kDown;
  return bus_->transmit(*this, frame);
}

void VirtualEndpoint::deliver(const CanFrame& frame, Nanos arrival, std::uint64_t seq,
                              bool delayed) noexcept {
  VirtualBusCounters& bus_counters = bus_->counters_;
  if (!open_) return;
  if (state_ == BusState::kBusOff || state_ == BusState::kDown) {
    ++counters_.rx_missed_bus_off;
    ++bus_counters.rx_missed_bus_off;
    return;
  }
  if (!accepts(frame)) {
    ++counters_.rx_filtered;
    ++bus_counters.rx_filtered;
    return;
  }
  Entry e{frame, seq};
  e.frame.timestamp = arrival;
  bool stored = false;
  if (delayed) {
    if (delayed_count_ < delayed_capacity_) {
      delayed_[delayed_count_++] = e;
      stored = true;
    }
  } else {
    stored = rx_.push(e);
  }
  if (!stored) {
    ++counters_.rx_overflow;
    ++bus_counters.rx_overflow;
  }
}

RecvResult VirtualEndpoint::receive(CanFrame& out, Nanos /*deadline*/) noexcept {
  RecvResult result;
  if (!open_ || bus_ == nullptr || state_ == BusState::kDown) {
    result.status = RecvStatus::kDown;
    return result;
  }
  const Nanos now = bus_->clock_.now();
  // Candidates: the oldest error event, the head of the FIFO, the earliest delayed frame; the
  // one with the smallest (arrival, sequence) that has arrived wins.
  enum class Source { kNone, kError, kRx, kDelayed } source = Source::kNone;
  Nanos best_t = 0;
  std::uint64_t best_seq = 0;
  std::size_t best_delayed = 0;
  auto better = [&](Nanos t, std::uint64_t seq) {
    return t <= now && (source == Source::kNone || t < best_t || (t == best_t && seq < best_seq));
  };
  if (!errors_.empty() && better(errors_.front().arrival, errors_.front().seq)) {
    source = Source::kError;
    best_t = errors_.front().arrival;
    best_seq = errors_.front().seq;
  }
  if (!rx_.empty() && better(rx_.front().frame.timestamp, rx_.front().seq)) {
    source = Source::kRx;
    best_t = rx_.front().frame.timestamp;
    best_seq = rx_.front().seq;
  }
  for (std::size_t i = 0; i < delayed_count_; ++i) {
    if (better(delayed_[i].frame.timestamp, delayed_[i].seq)) {
      source = Source::kDelayed;
      best_t = delayed_[i].frame.timestamp;
      best_seq = delayed_[i].seq;
      best_delayed = i;
    }
  }
  VirtualBusCounters& bus_counters = bus_->counters_;
  switch (source) {
    case Source::kNone:
      result.status = RecvStatus::kTimeout;
      break;
    case Source::kError:
      result.status = RecvStatus::kError;
      result.error = errors_.front().event;
      errors_.pop();
      ++counters_.error_events;
      ++bus_counters.error_events;
      break;
    case Source::kRx:
      out = rx_.front().frame;
      rx_.pop();
      result.status = RecvStatus::kFrame;
      break;
    case Source::kDelayed:
      out = delayed_[best_delayed].frame;
      delayed_[best_delayed] = delayed_[--delayed_count_];
      result.status = RecvStatus::kFrame;
      break;
  }
  if (result.status == RecvStatus::kFrame) {
    ++counters_.rx_frames;
    ++bus_counters.rx_frames;
  }
  return result;
}

void VirtualEndpoint::inject_state(BusState state, std::uint8_t tx_errors,
                                   std::uint8_t rx_errors) noexcept {
  state_ = state;
  if (state == BusState::kBusOff || state == BusState::kDown) {
    // A node that leaves the bus loses what it had not yet read, and its pending transmissions.
    rx_.clear();
    delayed_count_ = 0;
    tx_pending_.clear();
  }
  if (state == BusState::kDown || bus_ == nullptr) return;
  ErrorEntry e;
  e.event.state = state;
  e.event.tx_errors = tx_errors;
  e.event.rx_errors = rx_errors;
  e.arrival = bus_->clock_.now();
  e.seq = bus_->sequence_++;
  if (errors_.full()) errors_.pop();  // keep the newest: it tells the current state
  errors_.push(e);
}

// ---- VirtualBus ------------------------------------------------------------------------------

VirtualBus::VirtualBus(const Clock& clock, VirtualBusConfig config, std::string_view name)
    : clock_(clock),
      config_(config),
      name_(name),
      endpoints_(std::make_unique<VirtualEndpoint[]>(config.max_endpoints)) {
  for (std::size_t i = 0; i < config_.max_endpoints; ++i) endpoints_[i].init(this, i, config_);
}

VirtualEndpoint* VirtualBus::open_endpoint() noexcept {
  for (std::size_t i = 0; i < config_.max_endpoints; ++i) {
    VirtualEndpoint& e = endpoints_[i];
    if (!e.open_) {
      e.reset();
      e.open_ = true;
      return &e;
    }
  }
  return nullptr;
}

void VirtualBus::close_endpoint(VirtualEndpoint& endpoint) noexcept {
  endpoint.open_ = false;
  endpoint.reset();
}

std::size_t VirtualBus::open_count() const noexcept {
  std::size_t n = 0;
  for (std::size_t i = 0; i < config_.max_endpoints; ++i) n += endpoints_[i].open_ ? 1 : 0;
  return n;
}

SendStatus VirtualBus::transmit(VirtualEndpoint& sender, const CanFrame& frame) noexcept {
  auto reject = [&](SendStatus s) {
    ++sender.counters_.tx_rejected;
    ++counters_.tx_rejected;
    return s;
  };
  if (!frame.valid() || frame.len > 8) return reject(SendStatus::kInvalidFrame);
  if (sender.state_ == BusState::kDown) return reject(SendStatus::kDown);
  if (sender.state_ == BusState::kBusOff) return reject(SendStatus::kBusOff);

  const Nanos now = clock_.now();
  Nanos arrival = now;
  const std::uint32_t bits = can_frame_bits(frame, config_.stuffing);
  if (config_.bitrate > 0) {
    while (!sender.tx_pending_.empty() && sender.tx_pending_.front() <= now)
      sender.tx_pending_.pop();
    if (sender.tx_pending_.full()) return reject(SendStatus::kQueueFull);
    const Nanos start = std::max(now, busy_until_);
    arrival = start + can_bits_duration(bits, config_.bitrate);
    busy_until_ = arrival;
    sender.tx_pending_.push(arrival);
  }
  const std::uint64_t seq = sequence_++;
  counters_.bits += bits;
  sender.counters_.bits += bits;
  ++counters_.tx_frames;
  ++sender.counters_.tx_frames;

  FaultDecision fault;
  if (injector_ != nullptr)
    fault = injector_->on_transmit(frame, sender.index_, counters_.tx_frames - 1);
  CanFrame wire = wire_copy(frame);
  bool delayed = false;
  switch (fault.action) {
    case FaultAction::kPass:
      break;
    case FaultAction::kDrop:
      ++counters_.fault_dropped;
      return SendStatus::kOk;  // the sender cannot tell: the frame left its controller
    case FaultAction::kDelay:
      ++counters_.fault_delayed;
      arrival += std::max<Nanos>(fault.delay, 0);
      delayed = true;
      break;
    case FaultAction::kCorrupt:
      ++counters_.fault_corrupted;
      if (!wire.rtr) {
        for (std::size_t i = 0; i < wire.len; ++i) wire.data[i] ^= fault.xor_mask[i];
      }
      break;
  }
  for (std::size_t i = 0; i < config_.max_endpoints; ++i) {
    VirtualEndpoint& r = endpoints_[i];
    if (&r == &sender && !config_.receive_own) continue;
    r.deliver(wire, arrival, seq, delayed);
  }
  return SendStatus::kOk;
}

}  // namespace hip::hal
