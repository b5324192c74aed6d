// sim/epos/pdo_engine.hpp: the drive's process data objects (CiA 301 7.2.2): RPDO 1-4 and
// TPDO 1-4 built from the communication (1400-1403, 1800-1803) and mapping (1600-1603,
// 1A00-1A03) objects of the object dictionary. Validates mapping writes (0x06040041 not mappable,
// 0x06040042 PDO length, 0x06090030 COB-ID / transmission type) and decodes received RPDOs with
// length checks (EMCY 0x8210 too short: not processed; 0x8220 too long: the mapped bytes are used,
// CiA 301 7.2.2.2). Transmission types: 0 (acyclic synchronous), 1..240 (every n-th SYNC),
// 254/255 (event-driven: on change, at most once per inhibit time 18xx:03, and on the event timer
// 18xx:05). Synchronous RPDO data is applied at the next SYNC; TPDOs are encoded at the SYNC from
// the values the drive holds at that instant.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "firmware/canopen/cia301.hpp"
#include "firmware/canopen/epos4_objects.hpp"
#include "hal/can.hpp"
#include "sim/epos/frame_sink.hpp"
#include "sim/epos/object_dictionary.hpp"

namespace hip::sim::epos {

inline constexpr int kPdoCount = 4;
inline constexpr int kMaxMappedObjects = 8;

class PdoEngine {
 public:
  enum class RxResult : std::uint8_t {
    kNotPdo,    // not the COB-ID of a valid RPDO
    kApplied,   // event-driven RPDO: values written to the object dictionary
    kBuffered,  // synchronous RPDO: held until the next SYNC
    kTooShort,  // fewer bytes than mapped: discarded (EMCY 0x8210)
    kTooLong,   // more bytes than mapped: used, EMCY 0x8220
  };

  explicit PdoEngine(ObjectDictionary& od) : od_(od) {}

  // Mapping / communication parameter validation for an SDO write (generic checks passed).
  canopen::SdoAbort validate_write(const Entry& e, std::int64_t value) const noexcept;
  static bool is_pdo_object(std::uint16_t index) noexcept {
    return (index >= 0x1400 && index <= 0x1403) || (index >= 0x1600 && index <= 0x1603) ||
           (index >= 0x1800 && index <= 0x1803) || (index >= 0x1A00 && index <= 0x1A03);
  }
  static bool is_mapping_object(std::uint16_t index) noexcept {
    return (index >= 0x1600 && index <= 0x1603) || (index >= 0x1A00 && index <= 0x1A03);
  }

  // Recompiles the PDOs from the object dictionary (after a write, NMT start, reset).
  void rebuild() noexcept;
  // Entering NMT operational: SYNC counters restart, event-driven TPDOs go out at the next poll.
  void start() noexcept;

  // A frame from the bus; `too_long` reports the 0x8220 case when the result is kTooLong.
  RxResult on_frame(const hal::CanFrame& f) noexcept;
  // At SYNC: buffered synchronous RPDOs are written to the object dictionary. Returns true when
  // any was.
  bool apply_synchronous_rpdos() noexcept;
  // At SYNC: synchronous TPDOs due on this SYNC are sent.
  void on_sync(hal::Nanos now, FrameSink& out) noexcept;
  // Every step: event-driven TPDOs whose data changed (inhibit time permitting) or whose event
  // timer expired are sent.
  void poll_events(hal::Nanos now, FrameSink& out) noexcept;

  std::uint64_t rpdos_received() const noexcept { return rx_count_; }
  std::uint64_t tpdos_sent() const noexcept { return tx_count_; }
  // RPDOs that wrote the controlword 6040 (a command received, not the value left in 6040).
  std::uint64_t controlwords_received() const noexcept { return controlwords_received_; }

 private:
  struct Mapped {
    int row = -1;
    std::uint8_t bytes = 0;
  };
  struct Channel {
    bool valid = false;
    std::uint32_t cob_id = 0;
    std::uint8_t type = 255;
    hal::Nanos inhibit = 0;
    hal::Nanos event_timer = 0;
    std::array<Mapped, kMaxMappedObjects> map{};
    int mapped = 0;
    std::uint8_t length = 0;
    // rx: pending synchronous data; tx: last sent data and timing
    bool pending = false;
    std::array<std::uint8_t, 8> data{};
    bool sent_once = false;
    hal::Nanos last_sent = 0;
    int sync_counter = 0;
  };

  void compile(Channel& c, std::uint16_t comm, std::uint16_t map) noexcept;
  void decode(const Channel& c, const std::array<std::uint8_t, 8>& data) noexcept;
  std::array<std::uint8_t, 8> encode(const Channel& c) const noexcept;
  void send(Channel& c, hal::Nanos now, FrameSink& out) noexcept;
  canopen::SdoAbort validate_map_entry(bool rpdo, std::uint32_t entry) const noexcept;

  ObjectDictionary& od_;
  std::array<Channel, kPdoCount> rx_{};
  std::array<Channel, kPdoCount> tx_{};
  std::uint64_t rx_count_ = 0;
  std::uint64_t tx_count_ = 0;
  std::uint64_t controlwords_received_ = 0;
};

}  // namespace hip::sim::epos
