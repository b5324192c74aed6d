// firmware/app/event_traffic.hpp: where the bus's periodic non-cyclic CANopen traffic falls, so
// that the host protocol's status frame can step out of its way. The cyclic exchange (SYNC and the
// synchronous PDOs, bus_load.hpp) plus one 8-byte host frame fill 70 % of a 1 ms period at
// 1 Mbit/s in the worst case; heartbeats (CiA 301 7.2.8.3.2.2: the controller's own and each
// drive's, every 10 ms) and the statusword TPDO's event timer (every 100 ms) come on top. A host
// frame in the same period as one of them would push that period past 70 %; a period without the
// host frame stays within it.
//
// How: every frame the master sends or receives passes this decorator (between the master and the
// host frame tap). The node declares the sources whose interval its configuration fixes (its own
// and each drive's heartbeat, the TPDOs with an event timer: expect()); any other identifier's
// interval is learned from its last two appearances (one that repeats every period or faster is
// cyclic and ignored; a one-off such as an SDO exchange predicts once and is forgotten). A source
// is expected again one interval after its last appearance. busy(from, to) says whether such a
// frame was seen in [from, to) or is due there, give or take a twentieth of the period plus how
// far its last appearance was from its own forecast (its place in the queue moves its arrival).
// The host server then skips its frame for that period (host_server.hpp), at most
// kMaxYieldsInARow periods in a row so that replies and status are never held longer.
// Fixed-size table, no heap, no I/O.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "hal/can.hpp"
#include "hal/clock.hpp"

namespace hip::app {

inline constexpr std::size_t kEventSources = 24;
inline constexpr int kMaxYieldsInARow = 8;

class EventTrafficForecast {
 public:
  explicit EventTrafficForecast(hal::Nanos period) noexcept
      : period_(period), slack_(period / 20) {}

  // A source whose interval the configuration fixes (a heartbeat producer, a TPDO's event timer,
  // which restarts at every transmission): expected `interval` after each appearance. Returns
  // false when the table is full.
  bool expect(std::uint32_t cob_id, hal::Nanos interval) noexcept {
    for (Source& s : sources_) {
      if (s.used) continue;
      s = Source{cob_id, 0, interval, 0, true, true, false};
      return true;
    }
    return false;
  }

  void observe(const hal::CanFrame& f, hal::Nanos t) noexcept {
    const std::uint32_t key = f.id | (f.extended ? 0x8000'0000u : 0u);
    // Every frame of the cycle passes here: the entry a key had last time is tried first (a used
    // entry's key is unique in the table, so a match is the one the scan would find).
    std::uint8_t& hint = hints_[hint_index(key)];
    Source* s = nullptr;
    if (hint < kEventSources && sources_[hint].used && sources_[hint].key == key)
      s = &sources_[hint];
    Source* victim = nullptr;  // a free entry, else the learned one seen longest ago
    for (std::size_t i = 0; s == nullptr && i < kEventSources; ++i) {
      Source& c = sources_[i];
      if (c.used && c.key == key) {
        s = &c;
        hint = static_cast<std::uint8_t>(i);
        break;
      }
      if (c.used && c.fixed) continue;
      if (victim == nullptr || !c.used || (victim->used && c.last < victim->last)) victim = &c;
    }
    if (s == nullptr) {
      if (victim != nullptr) {
        *victim = Source{key, t, 0, 0, true, false, true};
        hint = static_cast<std::uint8_t>(victim - sources_.data());
      }
      return;
    }
    if (s->seen && t <= s->last) return;  // a stamp out of order says nothing about the interval
    // How far this appearance was from its forecast: a frame delayed in the queue (or one sent
    // early, on change) moves the forecast taken from it by as much, so that much more slack.
    s->deviation = (s->seen && s->interval > 0) ? distance(t, s->last + s->interval) : 0;
    if (!s->fixed && s->seen) s->interval = t - s->last;
    s->last = t;
    s->seen = true;
    s->event = s->interval > period_ + period_ / 2;
  }

  // A periodic non-cyclic frame seen in [from, to), or due there by its interval.
  bool busy(hal::Nanos from, hal::Nanos to) const noexcept {
    for (const Source& s : sources_) {
      if (!s.event) continue;  // unused, not seen yet, seen once, or cyclic
      if (s.last >= from && s.last < to) return true;
      const hal::Nanos next = s.last + s.interval;
      const hal::Nanos slack = slack_ + (s.deviation < 2 * period_ ? s.deviation : 2 * period_);
      if (next >= from - slack && next < to + slack) return true;
    }
    return false;
  }

 private:
  static constexpr hal::Nanos distance(hal::Nanos a, hal::Nanos b) noexcept {
    return a > b ? a - b : b - a;
  }
  struct Source {
    std::uint32_t key = 0;
    hal::Nanos last = 0;
    hal::Nanos interval = 0;   // fixed, or between the last two appearances (0 until seen twice)
    hal::Nanos deviation = 0;  // of the last appearance from its forecast
    bool used = false;
    bool fixed = false;  // interval from the configuration (expect)
    bool seen = false;
    // Used, seen, and its interval over one and a half periods (a periodic non-cyclic source):
    // the one test busy() makes of each entry, kept by observe() since busy() runs every cycle.
    bool event = false;
  };
  // A multiplicative hash that gives every identifier of a 3-drive bus its own hint (SYNC, EMCY,
  // the PDOs, SDO and heartbeats of nodes 1-3, the controller's heartbeat, the host protocol's
  // 0x680-0x6AF): two keys sharing a hint would miss it in turn every cycle and scan the table.
  static constexpr std::size_t kHints = 128;
  static constexpr std::size_t hint_index(std::uint32_t key) noexcept {
    return ((key * 631u) >> 8) % kHints;
  }
  hal::Nanos period_;
  hal::Nanos slack_;
  std::array<Source, kEventSources> sources_{};
  std::array<std::uint8_t, kHints> hints_{};  // per hashed key: the entry it had last, or stale
};

// The bus as the master uses it, with every frame it sends (at the clock's time) or receives (at
// its receive stamp) shown to the forecast.
class TrafficObservingBus final : public hal::CanBus {
 public:
  TrafficObservingBus(hal::CanBus& bus, const hal::Clock& clock,
                      EventTrafficForecast& forecast) noexcept
      : bus_(&bus), clock_(&clock), forecast_(&forecast) {}

  hal::SendStatus send(const hal::CanFrame& frame) noexcept override {
    const hal::SendStatus s = bus_->send(frame);
    if (s == hal::SendStatus::kOk) forecast_->observe(frame, clock_->now());
    return s;
  }
  hal::RecvResult receive(hal::CanFrame& out, hal::Nanos deadline) noexcept override {
    const hal::RecvResult r = bus_->receive(out, deadline);
    if (r.status == hal::RecvStatus::kFrame)
      forecast_->observe(out, out.timestamp != 0 ? out.timestamp : clock_->now());
    return r;
  }
  bool set_filters(std::span<const hal::CanFilter> filters) noexcept override {
    return bus_->set_filters(filters);
  }
  hal::BusState state() const noexcept override { return bus_->state(); }
  std::string_view name() const noexcept override { return bus_->name(); }

 private:
  hal::CanBus* bus_;
  const hal::Clock* clock_;
  EventTrafficForecast* forecast_;
};

}  // namespace hip::app
