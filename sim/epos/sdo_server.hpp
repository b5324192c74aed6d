// sim/epos/sdo_server.hpp: the drive's SDO server (CiA 301 7.2.4): expedited and segmented
// upload and download on the default SDO channel (0x600+ID -> 0x580+ID). Every wrong access is
// answered with its abort code (CiA 301 7.2.4.3.17); frames that are not SDO frames at all (DLC
// other than 8, RTR) are ignored and counted, as CANopen devices do, since answering them could
// collide with a legitimate transfer. Block transfer (ccs 5 and 6) is not supported by the EPOS4
// and is refused with 0x05040001.
// Device-specific write rules (device state, PDO mapping) are delegated to an SdoWriteHook so the
// protocol engine stays a plain state machine that a fuzzer can drive.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "firmware/canopen/cia301.hpp"
#include "hal/can.hpp"
#include "sim/epos/object_dictionary.hpp"

namespace hip::sim::epos {

class SdoWriteHook {
 public:
  virtual ~SdoWriteHook() = default;
  // Device checks after the generic ones (access, length, range) passed.
  virtual canopen::SdoAbort validate_write(const Entry& e, std::int64_t value) = 0;
  // Called after the value was stored.
  virtual void after_write(const Entry& e, std::int64_t value) = 0;
};

class SdoServer {
 public:
  using Payload = std::array<std::uint8_t, 8>;
  // A segmented transfer idle for longer than this is aborted with 0x05040000 (CANopenNode's
  // default; the EPOS4's own value is not documented in our sources).
  static constexpr hal::Nanos kTimeout = 1'000'000'000;
  // Longest segmented download accepted (the largest writable object is 4 bytes; the rest is
  // headroom so the length abort names the real problem).
  static constexpr std::size_t kMaxDownload = 64;

  SdoServer(ObjectDictionary& od, SdoWriteHook& hook) : od_(od), hook_(hook) {}

  // One client->server frame (its data bytes). Returns the server->client payload, if any.
  std::optional<Payload> on_request(std::span<const std::uint8_t> data, hal::Nanos now);
  // Aborts a segmented transfer that timed out; returns the abort payload when it does.
  std::optional<Payload> poll(hal::Nanos now);
  // Drops any transfer in progress (NMT reset, stop).
  void reset() noexcept { state_ = State::kIdle; }

  bool busy() const noexcept { return state_ != State::kIdle; }
  std::uint32_t ignored_frames() const noexcept { return ignored_; }
  canopen::SdoAbort last_abort() const noexcept { return last_abort_; }

  static Payload abort_payload(std::uint16_t index, std::uint8_t sub, canopen::SdoAbort code);

 private:
  enum class State : std::uint8_t { kIdle, kDownload, kUpload };

  Payload abort(std::uint16_t index, std::uint8_t sub, canopen::SdoAbort code);
  Payload initiate_download(std::span<const std::uint8_t> d, hal::Nanos now);
  Payload download_segment(std::span<const std::uint8_t> d, hal::Nanos now);
  Payload initiate_upload(std::span<const std::uint8_t> d, hal::Nanos now);
  Payload upload_segment(std::span<const std::uint8_t> d, hal::Nanos now);
  canopen::SdoAbort commit_write(std::uint16_t index, std::uint8_t sub,
                                 std::span<const std::uint8_t> bytes);

  ObjectDictionary& od_;
  SdoWriteHook& hook_;
  State state_ = State::kIdle;
  std::uint16_t index_ = 0;
  std::uint8_t sub_ = 0;
  bool toggle_ = false;
  std::optional<std::size_t> indicated_size_;
  std::vector<std::uint8_t> buffer_;
  std::size_t offset_ = 0;
  hal::Nanos last_activity_ = 0;
  std::uint32_t ignored_ = 0;
  canopen::SdoAbort last_abort_ = canopen::SdoAbort::kNone;
};

}  // namespace hip::sim::epos
