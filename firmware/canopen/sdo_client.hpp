// firmware/canopen/sdo_client.hpp: SDO client for one server node (CiA 301 7.2.4), expedited and
// segmented upload/download, as a non-blocking state machine: start a transfer, feed it every
// received frame with process(frame, now), call poll(now) for the timeout. It sends through the
// injected hal::CanBus and never waits. For configuration only, never in the cyclic path.
// Protocol errors abort the transfer with the CiA 301 abort code (sent to the server as well);
// a server abort is reported with its code, named by sdo_abort_name().
// One leniency: the initiate answer to the previous transfer (same command specifier and object),
// arriving during the next one, is dropped as a late duplicate instead of aborting the transfer.
// A server that was stalled past our timeout answers the timed-out request late, and the request
// sent again, too; the caller that retried (drive_config.hpp) has taken the first answer and moved
// on, and the second must not fail the next object.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "firmware/canopen/cia301.hpp"
#include "firmware/canopen/epos4_objects.hpp"
#include "hal/can.hpp"

namespace hip::canopen {

enum class SdoState : std::uint8_t {
  kIdle,
  kDownloadInitiate,  // waiting for 0x60
  kDownloadSegment,   // waiting for 0x20|t
  kUploadInitiate,    // waiting for 0x4x / 0x41
  kUploadSegment,     // waiting for 0x00|t|n|c
  kDone,              // last transfer succeeded
  kFailed,            // last transfer aborted (see result())
};

enum class SdoError : std::uint8_t {
  kNone,
  kServerAbort,  // the server sent an abort (code in result().abort)
  kTimeout,      // no answer within the timeout (client sent abort 0x05040000)
  kProtocol,     // unexpected answer (client sent abort with the matching code)
  kSendFailed,   // the bus refused a frame
  kBusy,         // a transfer was started while another was in progress
  kTooLarge,     // data larger than the client buffer
};

constexpr std::string_view sdo_error_name(SdoError e) noexcept {
  switch (e) {
    case SdoError::kNone:
      return "none";
    case SdoError::kServerAbort:
      return "server aborted";
    case SdoError::kTimeout:
      return "timed out";
    case SdoError::kProtocol:
      return "protocol error";
    case SdoError::kSendFailed:
      return "send failed";
    case SdoError::kBusy:
      return "client busy";
    case SdoError::kTooLarge:
      return "data too large";
  }
  return "unknown";
}

struct SdoResult {
  SdoError error = SdoError::kNone;
  SdoAbort abort = SdoAbort::kNone;
  ObjectAddress object{};
};

class SdoClient {
 public:
  static constexpr std::size_t kMaxData = 64;                // largest object this client moves
  static constexpr hal::Nanos kDefaultTimeout = 50'000'000;  // 50 ms per request/response

  SdoClient() = default;  // unattached: every request fails with kSendFailed until attach()
  SdoClient(hal::CanBus& bus, NodeId server, hal::Nanos timeout = kDefaultTimeout) noexcept
      : bus_(&bus), node_(server), timeout_(timeout) {}
  void attach(hal::CanBus& bus, NodeId server, hal::Nanos timeout = kDefaultTimeout) noexcept {
    bus_ = &bus;
    node_ = server;
    timeout_ = timeout;
    state_ = SdoState::kIdle;
    prev_scs_ = 0xFF;  // a new server (or the same one rebooted): nothing of the old one is late
  }

  // Starts a download (write). Up to 4 bytes go expedited, longer data segmented.
  bool download(ObjectAddress obj, std::span<const std::uint8_t> data, hal::Nanos now) noexcept;
  bool download_u32(ObjectAddress obj, std::uint32_t value, std::uint8_t size,
                    hal::Nanos now) noexcept;
  // Starts an upload (read).
  bool upload(ObjectAddress obj, hal::Nanos now) noexcept;

  // Feeds a received frame; returns true if it was this client's (COB-ID 0x580 + node).
  bool process(const hal::CanFrame& frame, hal::Nanos now) noexcept;
  // Times the transfer out (sends abort 0x05040000) once `now` passes the response deadline.
  void poll(hal::Nanos now) noexcept;

  SdoState state() const noexcept { return state_; }
  bool busy() const noexcept {
    return state_ != SdoState::kIdle && state_ != SdoState::kDone && state_ != SdoState::kFailed;
  }
  const SdoResult& result() const noexcept { return result_; }
  // The uploaded bytes of the last successful upload.
  std::span<const std::uint8_t> data() const noexcept { return {buf_.data(), size_}; }
  std::uint32_t data_u32() const noexcept;
  NodeId node() const noexcept { return node_; }

 private:
  bool send(const std::array<std::uint8_t, 8>& d) noexcept;
  bool send_segment() noexcept;
  void fail(SdoError e, SdoAbort code, bool send_abort) noexcept;
  void begin(ObjectAddress obj, std::uint8_t initiate_scs) noexcept;
  void finish() noexcept { state_ = SdoState::kDone; }

  hal::CanBus* bus_ = nullptr;
  NodeId node_ = 0;
  hal::Nanos timeout_ = kDefaultTimeout;
  hal::Nanos deadline_ = 0;
  SdoState state_ = SdoState::kIdle;
  SdoResult result_{};
  ObjectAddress obj_{};
  std::array<std::uint8_t, kMaxData> buf_{};
  std::size_t size_ = 0;      // bytes to download / bytes uploaded so far
  std::size_t offset_ = 0;    // next byte to send (segmented download)
  std::size_t expected_ = 0;  // size announced by the server (segmented upload), 0 = unknown
  bool toggle_ = false;
  std::uint8_t initiate_scs_ = 0xFF;  // the initiate answer this transfer expects
  std::uint8_t prev_scs_ = 0xFF;      // ... and the previous transfer expected (0xFF: none)
  ObjectAddress prev_obj_{};
};

}  // namespace hip::canopen
