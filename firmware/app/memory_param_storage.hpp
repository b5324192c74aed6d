// firmware/app/memory_param_storage.hpp: a ParamStorage in RAM with flash semantics (erased =
// 0xFF, programming only clears bits), for the tests and lockstep runs. A power loss can be
// injected: after `cut_after_bytes` more programmed bytes every write stops short (the bytes
// before the cut are written, the call fails), which is what a torn write leaves in a flash slot.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "firmware/app/param_storage.hpp"

namespace hip::app {

template <std::size_t SlotBytes = 2048>
class MemoryParamStorage final : public ParamStorage {
 public:
  MemoryParamStorage() noexcept {
    for (auto& s : slots_) s.fill(0xFF);
  }
  std::size_t slot_size() const noexcept override { return SlotBytes; }
  bool read(std::size_t slot, std::size_t offset, std::span<std::uint8_t> out) noexcept override {
    if (slot >= kSlots || offset > SlotBytes || out.size() > SlotBytes - offset) return false;
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = slots_[slot][offset + i];
    return true;
  }
  bool erase(std::size_t slot) noexcept override {
    if (slot >= kSlots) return false;
    ++erases_;
    slots_[slot].fill(0xFF);
    return true;
  }
  bool program(std::size_t slot, std::size_t offset,
               std::span<const std::uint8_t> data) noexcept override {
    if (slot >= kSlots || offset > SlotBytes || data.size() > SlotBytes - offset) return false;
    for (std::size_t i = 0; i < data.size(); ++i) {
      if (cut_armed_ && cut_after_ == 0) return false;  // power lost here
      if (cut_armed_) --cut_after_;
      slots_[slot][offset + i] &= data[i];
    }
    return true;
  }

  // The next `bytes` programmed bytes are written, then power is lost.
  void cut_after_bytes(std::size_t bytes) noexcept {
    cut_armed_ = true;
    cut_after_ = bytes;
  }
  void restore_power() noexcept { cut_armed_ = false; }
  std::array<std::uint8_t, SlotBytes>& slot(std::size_t i) noexcept { return slots_[i]; }
  int erases() const noexcept { return erases_; }

 private:
  std::array<std::array<std::uint8_t, SlotBytes>, kSlots> slots_{};
  bool cut_armed_ = false;
  std::size_t cut_after_ = 0;
  int erases_ = 0;
};

}  // namespace hip::app
