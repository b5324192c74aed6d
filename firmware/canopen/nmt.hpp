// firmware/canopen/nmt.hpp: NMT master commands and the SYNC producer (CiA 301 7.2.8.3.1, 7.2.5).
// The SYNC producer does not own time: the control cycle calls it once per period
// (docs/DESIGN.md section 2).
#pragma once

#include <cstdint>

#include "firmware/canopen/cia301.hpp"
#include "hal/can.hpp"

namespace hip::canopen {

// [cs, node] on COB-ID 0; node 0 addresses every node.
constexpr hal::CanFrame nmt_frame(NmtCommand cmd, NodeId node) noexcept {
  hal::CanFrame f{};
  f.id = cob::kNmt;
  f.len = 2;
  f.data[0] = static_cast<std::uint8_t>(cmd);
  f.data[1] = node;
  return f;
}

inline hal::SendStatus send_nmt(hal::CanBus& bus, NmtCommand cmd, NodeId node) noexcept {
  return bus.send(nmt_frame(cmd, node));
}

// SYNC without the optional counter byte (1006/1019 absent on the EPOS4: 0 data bytes).
class SyncProducer {
 public:
  hal::SendStatus produce(hal::CanBus& bus) noexcept {
    hal::CanFrame f{};
    f.id = cob::kSync;
    f.len = 0;
    const hal::SendStatus s = bus.send(f);
    if (s == hal::SendStatus::kOk) {
      ++sent_;
    } else {
      ++failed_;
    }
    return s;
  }
  std::uint64_t sent() const noexcept { return sent_; }
  std::uint64_t failed() const noexcept { return failed_; }

 private:
  std::uint64_t sent_ = 0;
  std::uint64_t failed_ = 0;
};

}  // namespace hip::canopen
