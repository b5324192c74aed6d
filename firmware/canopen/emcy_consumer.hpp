// firmware/canopen/emcy_consumer.hpp: EMCY consumer for one node (CiA 301 7.2.7): error code
// (U16 LE), error register (1001), five manufacturer bytes. Codes are named by emcy_name().
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

#include "firmware/canopen/cia301.hpp"
#include "firmware/canopen/epos4_objects.hpp"
#include "hal/can.hpp"

namespace hip::canopen {

struct EmcyMessage {
  std::uint16_t code = 0;
  std::uint8_t error_register = 0;
  std::array<std::uint8_t, 5> manufacturer{};
  hal::Nanos time = 0;
  std::string_view name() const noexcept { return emcy_name(code); }
};

class EmcyConsumer {
 public:
  EmcyConsumer() = default;
  explicit EmcyConsumer(NodeId node) noexcept : node_(node) {}

  // Returns true if the frame was this node's EMCY (COB-ID 0x80 + node) and well formed.
  bool process(const hal::CanFrame& f, hal::Nanos now) noexcept {
    if (f.extended || f.rtr || f.id != cob::kEmcy + node_) return false;
    if (f.len != 8) {
      ++malformed_;
      return false;
    }
    last_.code = static_cast<std::uint16_t>(f.data[0] | (f.data[1] << 8));
    last_.error_register = f.data[2];
    for (int i = 0; i < 5; ++i) last_.manufacturer[i] = f.data[3 + i];
    last_.time = now;
    if (last_.code != 0) {
      ++count_;
      last_error_ = last_;
    }
    return true;
  }

  const EmcyMessage& last() const noexcept { return last_; }  // may be an error reset (0)
  const EmcyMessage& last_error() const noexcept { return last_error_; }  // last non-zero code
  std::uint32_t count() const noexcept { return count_; }
  std::uint32_t malformed() const noexcept { return malformed_; }

 private:
  NodeId node_ = 0;
  EmcyMessage last_{};
  EmcyMessage last_error_{};
  std::uint32_t count_ = 0;
  std::uint32_t malformed_ = 0;
};

}  // namespace hip::canopen
