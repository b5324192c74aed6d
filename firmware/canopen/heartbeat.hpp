// firmware/canopen/heartbeat.hpp: heartbeat consumer (one per drive) and producer (the
// controller), CiA 301 7.2.8.3.2.2. The consumer also detects boot-up (state 0x00), which is how
// the master knows a drive has (re)started. Consumer time should exceed the producer period by at
// least 20 ms (docs/epos4-facts.md section 2), so a single lost heartbeat never trips it.
#pragma once

#include <cstdint>
#include <optional>

#include "firmware/canopen/cia301.hpp"
#include "hal/can.hpp"

namespace hip::canopen {

inline constexpr hal::Nanos kNanosPerMs = 1'000'000;

// Periodic frames lost between two that arrived `last` and `now` apart, for a producer with
// `period`: a gap of k periods (rounded) hides k - 1 frames. Jitter below half a period is no loss.
constexpr std::uint64_t missed_periods(hal::Nanos last, hal::Nanos now, hal::Nanos period,
                                       bool armed) noexcept {
  if (!armed || period <= 0 || now <= last) return 0;
  const hal::Nanos k = (now - last + period / 2) / period;
  return k > 1 ? static_cast<std::uint64_t>(k - 1) : 0;
}

class HeartbeatConsumer {
 public:
  enum class Event : std::uint8_t { kNone, kBootUp, kStateChange, kHeartbeat };

  HeartbeatConsumer() = default;
  // `period_ms` (the producer's 1017, 0 = unknown) lets the consumer count individual lost
  // heartbeats from the gaps between those that arrive, long before the timeout trips.
  HeartbeatConsumer(NodeId node, std::uint16_t timeout_ms, std::uint16_t period_ms = 0) noexcept
      : node_(node), timeout_(timeout_ms * kNanosPerMs), period_(period_ms * kNanosPerMs) {}

  // Arms or disarms (timeout 0) the watch; it starts with the first heartbeat received.
  void set_timeout_ms(std::uint16_t ms) noexcept { timeout_ = ms * kNanosPerMs; }

  // Feeds a frame; returns the event if it was this node's heartbeat (COB-ID 0x700 + node).
  std::optional<Event> process(const hal::CanFrame& f, hal::Nanos now) noexcept {
    if (f.extended || f.rtr || f.id != cob::kHeartbeat + node_) return std::nullopt;
    if (f.len != 1) {
      ++malformed_;
      return Event::kNone;
    }
    const auto st = static_cast<NmtState>(f.data[0] & 0x7F);
    missed_ += missed_periods(last_, now, period_,
                              seen_ && st != NmtState::kBootUp && state_ != NmtState::kBootUp);
    last_ = now;
    seen_ = true;
    lost_ = false;
    ++received_;
    if (st == NmtState::kBootUp) {
      ++boot_ups_;
      state_ = st;
      return Event::kBootUp;
    }
    const bool changed = st != state_;
    state_ = st;
    return changed ? Event::kStateChange : Event::kHeartbeat;
  }

  // True on the call that first sees the timeout expire (edge), then lost() stays true.
  bool check(hal::Nanos now) noexcept {
    if (timeout_ == 0 || !seen_ || lost_ || state_ == NmtState::kBootUp) return false;
    if (now - last_ > timeout_) {
      lost_ = true;
      ++losses_;
      return true;
    }
    return false;
  }

  NodeId node() const noexcept { return node_; }
  NmtState state() const noexcept { return state_; }
  bool seen() const noexcept { return seen_; }
  bool lost() const noexcept { return lost_; }
  std::uint32_t boot_ups() const noexcept { return boot_ups_; }
  std::uint32_t losses() const noexcept { return losses_; }
  std::uint32_t malformed() const noexcept { return malformed_; }
  std::uint64_t received() const noexcept { return received_; }
  std::uint64_t missed() const noexcept { return missed_; }  // heartbeats inferred lost from gaps

 private:
  NodeId node_ = 0;
  hal::Nanos timeout_ = 0;
  hal::Nanos period_ = 0;
  hal::Nanos last_ = 0;
  std::uint64_t missed_ = 0;
  NmtState state_ = NmtState::kBootUp;
  bool seen_ = false;
  bool lost_ = false;
  std::uint32_t boot_ups_ = 0;
  std::uint32_t losses_ = 0;
  std::uint32_t malformed_ = 0;
  std::uint64_t received_ = 0;
};

class HeartbeatProducer {
 public:
  HeartbeatProducer() = default;
  HeartbeatProducer(NodeId node, std::uint16_t period_ms) noexcept
      : node_(node), period_(period_ms * kNanosPerMs) {}

  // Sends a heartbeat with `state` when one is due (first call sends at once). Drift-free: the
  // next one is due one period after the previous due time, not after `now`.
  bool poll(hal::CanBus& bus, NmtState state, hal::Nanos now) noexcept {
    if (period_ == 0 || (started_ && now < next_)) return false;
    next_ = started_ ? next_ + period_ : now + period_;
    if (next_ <= now) next_ = now + period_;  // skipped periods: do not burst
    started_ = true;
    hal::CanFrame f{};
    f.id = cob::kHeartbeat + node_;
    f.len = 1;
    f.data[0] = static_cast<std::uint8_t>(state);
    return bus.send(f) == hal::SendStatus::kOk;
  }
  void stop() noexcept { period_ = 0; }

 private:
  NodeId node_ = 0;
  hal::Nanos period_ = 0;
  hal::Nanos next_ = 0;
  bool started_ = false;
};

}  // namespace hip::canopen
