// sim/epos/frame_sink.hpp: where an emulated drive puts the frames it transmits. The drive never
// owns a bus: the runner decides whether frames go straight onto a hal::CanBus (BusSink), or into
// a queue that a lockstep runner or a test drains in a deterministic order (FrameQueue).
#pragma once

#include <cstdint>
#include <vector>

#include "hal/can.hpp"

namespace hip::sim::epos {

class FrameSink {
 public:
  virtual ~FrameSink() = default;
  virtual void emit(const hal::CanFrame& frame) = 0;
};

// Sends every frame on a bus; counts the ones the bus refused (queue full, bus off, down).
class BusSink final : public FrameSink {
 public:
  explicit BusSink(hal::CanBus& bus) : bus_(bus) {}
  void emit(const hal::CanFrame& frame) override {
    if (bus_.send(frame) != hal::SendStatus::kOk) ++refused_;
  }
  std::uint64_t refused() const noexcept { return refused_; }

 private:
  hal::CanBus& bus_;
  std::uint64_t refused_ = 0;
};

// Collects frames in transmission order.
class FrameQueue final : public FrameSink {
 public:
  void emit(const hal::CanFrame& frame) override { frames.push_back(frame); }
  std::vector<hal::CanFrame> frames;
};

}  // namespace hip::sim::epos
