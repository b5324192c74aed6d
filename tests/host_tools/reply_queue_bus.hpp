// tests/host_tools/reply_queue_bus.hpp: the controller's side of hipctl's host client in tests,
// as a bus: a derived class answers what hipctl sends (send) by queueing replies; receive hands
// them out in order and, between replies, the controller's StatusLink frame (its wire map, and
// the last seq its frame gate admitted), which hipctl waits for before it sends.
#pragma once

#include <cstdint>
#include <deque>
#include <span>
#include <string_view>

#include "firmware/app/host_protocol.hpp"
#include "hal/can.hpp"

namespace hip::tools::test {

class ReplyQueueBus : public hal::CanBus {
 public:
  explicit ReplyQueueBus(std::string_view name) : name_(name) {}
  hal::RecvResult receive(hal::CanFrame& out, hal::Nanos) noexcept override {
    namespace host = app::host;
    if (replies.empty()) {
      out = host::make_frame(*host::find_message(host::id::kStatusLink));
      host::write_raw(out, host::signal(host::id::kStatusLink, "wire_map_version"),
                      host::kWireMapVersion);
      host::write_raw(out, host::signal(host::id::kStatusLink, "last_seq"), last_admitted_seq());
      return {hal::RecvStatus::kFrame, {}};
    }
    out = replies.front();
    replies.pop_front();
    return {hal::RecvStatus::kFrame, {}};
  }
  bool set_filters(std::span<const hal::CanFilter>) noexcept override { return true; }
  hal::BusState state() const noexcept override { return hal::BusState::kErrorActive; }
  std::string_view name() const noexcept override { return name_; }

  std::deque<hal::CanFrame> replies;

 protected:
  virtual std::uint8_t last_admitted_seq() const noexcept { return 0; }

 private:
  std::string_view name_;
};

}  // namespace hip::tools::test
