// tests/canopen/recording_bus.hpp: a hal::CanBus for unit tests: records what is sent, delivers
// what the test queued. Fixed-size storage like the firmware it tests.
#pragma once

#include <cstddef>
#include <deque>
#include <string_view>
#include <vector>

#include "hal/can.hpp"

namespace hip::canopen::test {

class RecordingBus final : public hal::CanBus {
 public:
  hal::SendStatus send(const hal::CanFrame& f) noexcept override {
    if (refuse_sends) return hal::SendStatus::kQueueFull;
    sent.push_back(f);
    return hal::SendStatus::kOk;
  }
  hal::RecvResult receive(hal::CanFrame& out, hal::Nanos) noexcept override {
    if (rx.empty()) return {hal::RecvStatus::kTimeout, {}};
    out = rx.front();
    rx.pop_front();
    return {hal::RecvStatus::kFrame, {}};
  }
  bool set_filters(std::span<const hal::CanFilter>) noexcept override { return true; }
  hal::BusState state() const noexcept override { return hal::BusState::kErrorActive; }
  std::string_view name() const noexcept override { return "test:recording"; }

  void queue(const hal::CanFrame& f) { rx.push_back(f); }
  hal::CanFrame take_last() {
    hal::CanFrame f = sent.back();
    sent.clear();
    return f;
  }

  std::vector<hal::CanFrame> sent;
  std::deque<hal::CanFrame> rx;
  bool refuse_sends = false;
};

inline hal::CanFrame frame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
  hal::CanFrame f{};
  f.id = id;
  std::size_t i = 0;
  for (auto b : bytes) f.data[i++] = b;
  f.len = static_cast<std::uint8_t>(i);
  return f;
}

}  // namespace hip::canopen::test
