// hal/can.hpp: the CAN frame and the bus interface every backend implements (SocketCAN, the UDP
// software bus, the in-process virtual bus, the MCU's bxCAN). Firmware sees only this.
// Classical CAN 2.0A/2.0B (ISO 11898-1); CAN FD frames use the same template with 64 bytes so
// the cyclic path never carries (or copies) FD-sized buffers.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace hip::hal {

using Nanos = std::int64_t;  // monotonic nanoseconds in the bus's clock domain (hal::Clock)

inline constexpr std::uint32_t kStdIdMask = 0x7FFu;
inline constexpr std::uint32_t kExtIdMask = 0x1FFFFFFFu;

template <std::size_t MaxData>
struct BasicCanFrame {
  static constexpr std::size_t kMaxData = MaxData;
  std::uint32_t id = 0;   // 11-bit (standard) or 29-bit (extended) identifier, no flag bits
  bool extended = false;  // 29-bit identifier (CAN 2.0B)
  bool rtr = false;       // remote transmission request (classical CAN only)
  std::uint8_t len = 0;   // data length in bytes (0..8 classical; DLC for RTR frames)
  std::array<std::uint8_t, MaxData> data{};
  Nanos timestamp = 0;  // receive time (backend's clock); 0 when not stamped

  constexpr bool valid() const noexcept {
    return len <= MaxData && (extended ? id <= kExtIdMask : id <= kStdIdMask);
  }
};

using CanFrame = BasicCanFrame<8>;
using CanFdFrame = BasicCanFrame<64>;

// Bus state per ISO 11898-1 fault confinement.
enum class BusState : std::uint8_t { kErrorActive, kErrorWarning, kErrorPassive, kBusOff, kDown };

// Result of send(): never blocks; a full queue or a bus-off is reported, not waited out.
enum class SendStatus : std::uint8_t { kOk, kQueueFull, kBusOff, kDown, kInvalidFrame, kIoError };

// Result of receive().
enum class RecvStatus : std::uint8_t {
  kFrame,    // a data or remote frame was written to the output
  kError,    // an error frame / bus state change was observed; see ErrorEvent
  kTimeout,  // the deadline passed with nothing to deliver
  kDown,     // interface down or closed
  kIoError,
};

// What an error frame (or an equivalent controller report) said.
struct ErrorEvent {
  BusState state = BusState::kErrorActive;
  std::uint32_t error_class = 0;  // Linux CAN_ERR_* class bits where available
  std::uint8_t tx_errors = 0;     // transmit error counter (TEC)
  std::uint8_t rx_errors = 0;     // receive error counter (REC)
};

struct RecvResult {
  RecvStatus status = RecvStatus::kTimeout;
  ErrorEvent error{};  // valid when status == kError
};

// Acceptance filter: a frame passes when (frame.id & mask) == (id & mask) and, if match_ext,
// frame.extended == extended. No filters installed means every frame passes.
struct CanFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;
  bool extended = false;
  bool match_ext = true;
};

inline constexpr std::size_t kMaxFilters = 16;

class CanBus {
 public:
  virtual ~CanBus() = default;

  // Queues one frame for transmission; never blocks.
  virtual SendStatus send(const CanFrame& frame) noexcept = 0;

  // Delivers the next frame (or error event) that is available by `deadline` (absolute time in
  // the bus's clock domain). A deadline in the past polls. Never busy-waits.
  virtual RecvResult receive(CanFrame& out, Nanos deadline) noexcept = 0;

  // Replaces the acceptance filters (at most kMaxFilters); an empty span accepts everything.
  // Returns false if the backend cannot install them.
  virtual bool set_filters(std::span<const CanFilter> filters) noexcept = 0;

  virtual BusState state() const noexcept = 0;

  // The bus string this bus was opened with, e.g. "virtual:lockstep".
  virtual std::string_view name() const noexcept = 0;
};

constexpr bool filter_matches(const CanFilter& f, const CanFrame& frame) noexcept {
  if (f.match_ext && f.extended != frame.extended) return false;
  return (frame.id & f.mask) == (f.id & f.mask);
}

}  // namespace hip::hal
