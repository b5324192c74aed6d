// sim/epos/pdo_engine.cpp: PDO mapping validation, compilation, RPDO decoding and TPDO
// triggering (CiA 301 7.2.2, 7.5.2.35-7.5.2.38).
#include "sim/epos/pdo_engine.hpp"

namespace hip::sim::epos {

using canopen::SdoAbort;

namespace {
constexpr bool valid_transmission_type(std::int64_t t) { return t <= 240 || t >= 254; }
constexpr std::uint32_t kCanIdBits = 0x1FFFFFFF;
constexpr std::uint32_t kExtendedFrameBit = 0x20000000;
}  // namespace

SdoAbort PdoEngine::validate_map_entry(bool rpdo, std::uint32_t entry) const noexcept {
  if (entry == 0) return SdoAbort::kNone;  // an empty slot
  const auto index = static_cast<std::uint16_t>(entry >> 16);
  const auto sub = static_cast<std::uint8_t>((entry >> 8) & 0xFF);
  const auto bits = static_cast<std::uint8_t>(entry & 0xFF);
  const int row = od_.row(index, sub);
  if (row < 0) return SdoAbort::kNotMappable;  // includes dummy entries: the EPOS4 has none
  const Entry& e = od_.entry(row);
  if (!e.pdo_mappable || bits != value_bits(e.type)) return SdoAbort::kNotMappable;
  const bool readable = e.access != Access::kWo;
  const bool writable = e.access == Access::kRw || e.access == Access::kWo;
  if (rpdo ? !writable : !readable) return SdoAbort::kNotMappable;
  return SdoAbort::kNone;
}

SdoAbort PdoEngine::validate_write(const Entry& e, std::int64_t value) const noexcept {
  const std::uint16_t idx = e.index;
  const bool rpdo = idx < 0x1800;
  if (is_mapping_object(idx)) {
    const std::int64_t count = od_.get({idx, 0});
    if (e.sub == 0) {
      int bits = 0;
      for (std::uint8_t i = 1; i <= value; ++i) {
        const auto entry = static_cast<std::uint32_t>(od_.get({idx, i}));
        if (entry == 0 || validate_map_entry(rpdo, entry) != SdoAbort::kNone) {
          return SdoAbort::kNotMappable;
        }
        bits += static_cast<int>(entry & 0xFF);
      }
      return bits > 64 ? SdoAbort::kPdoLength : SdoAbort::kNone;
    }
    // CiA 301: entries change only while sub 0 is 0 (the PDO is "deactivated").
    if (count != 0) return SdoAbort::kUnsupportedAccess;
    return validate_map_entry(rpdo, static_cast<std::uint32_t>(value));
  }
  // Communication parameters.
  if (e.sub == 1) {
    const auto v = static_cast<std::uint32_t>(value);
    const auto old = static_cast<std::uint32_t>(od_.get({idx, 1}));
    if (v & kExtendedFrameBit) return SdoAbort::kRange;  // 11-bit identifiers only
    const std::uint32_t id = v & kCanIdBits;
    if (id == 0 || id > hal::kStdIdMask) return SdoAbort::kRange;
    // A valid PDO keeps its identifier: clear the valid bit first (CiA 301 7.5.2.35).
    const bool old_valid = !(old & canopen::cob::kPdoInvalidBit);
    const bool new_valid = !(v & canopen::cob::kPdoInvalidBit);
    if (old_valid && new_valid && id != (old & kCanIdBits)) return SdoAbort::kRange;
    return SdoAbort::kNone;
  }
  if (e.sub == 2 && !valid_transmission_type(value)) return SdoAbort::kRange;
  return SdoAbort::kNone;
}

void PdoEngine::compile(Channel& c, std::uint16_t comm, std::uint16_t map) noexcept {
  const auto cob = static_cast<std::uint32_t>(od_.get({comm, 1}));
  c.valid = !(cob & canopen::cob::kPdoInvalidBit);
  c.cob_id = cob & hal::kStdIdMask;
  c.type = static_cast<std::uint8_t>(od_.get({comm, 2}));
  c.inhibit = od_.row(comm, 3) >= 0 ? od_.get({comm, 3}) * 100'000 : 0;        // 100 us units
  c.event_timer = od_.row(comm, 5) >= 0 ? od_.get({comm, 5}) * 1'000'000 : 0;  // ms
  c.mapped = 0;
  c.length = 0;
  const auto n = static_cast<int>(od_.get({map, 0}));
  for (int i = 1; i <= n && i <= kMaxMappedObjects; ++i) {
    const auto entry = static_cast<std::uint32_t>(od_.get({map, static_cast<std::uint8_t>(i)}));
    const int row = od_.row(static_cast<std::uint16_t>(entry >> 16),
                            static_cast<std::uint8_t>((entry >> 8) & 0xFF));
    if (row < 0) continue;  // cannot happen: entries are validated when written
    c.map[static_cast<std::size_t>(c.mapped++)] = {row,
                                                   static_cast<std::uint8_t>((entry & 0xFF) / 8)};
    c.length = static_cast<std::uint8_t>(c.length + (entry & 0xFF) / 8);
  }
  if (c.mapped == 0) c.valid = false;
  c.pending = false;
}

void PdoEngine::rebuild() noexcept {
  for (int n = 0; n < kPdoCount; ++n) {
    compile(rx_[static_cast<std::size_t>(n)], static_cast<std::uint16_t>(0x1400 + n),
            static_cast<std::uint16_t>(0x1600 + n));
    compile(tx_[static_cast<std::size_t>(n)], static_cast<std::uint16_t>(0x1800 + n),
            static_cast<std::uint16_t>(0x1A00 + n));
  }
}

void PdoEngine::start() noexcept {
  rebuild();
  for (Channel& c : tx_) {
    c.sent_once = false;
    c.sync_counter = 0;
  }
}

void PdoEngine::decode(const Channel& c, const std::array<std::uint8_t, 8>& data) noexcept {
  std::size_t offset = 0;
  for (int i = 0; i < c.mapped; ++i) {
    const Mapped& m = c.map[static_cast<std::size_t>(i)];
    const Entry& e = od_.entry(m.row);
    od_.set_row(m.row,
                decode_value(e, std::span<const std::uint8_t>(data).subspan(offset, m.bytes)));
    if (e.address() == canopen::od::kControlword) ++controlwords_received_;
    offset += m.bytes;
  }
}

std::array<std::uint8_t, 8> PdoEngine::encode(const Channel& c) const noexcept {
  std::array<std::uint8_t, 8> data{};
  std::size_t offset = 0;
  for (int i = 0; i < c.mapped; ++i) {
    const Mapped& m = c.map[static_cast<std::size_t>(i)];
    encode_value(od_.entry(m.row), od_.get_row(m.row),
                 std::span<std::uint8_t>(data).subspan(offset, m.bytes));
    offset += m.bytes;
  }
  return data;
}

PdoEngine::RxResult PdoEngine::on_frame(const hal::CanFrame& f) noexcept {
  if (f.extended || f.rtr) return RxResult::kNotPdo;
  for (Channel& c : rx_) {
    if (!c.valid || c.cob_id != f.id) continue;
    if (f.len < c.length) return RxResult::kTooShort;
    ++rx_count_;
    std::array<std::uint8_t, 8> data{};
    for (std::size_t i = 0; i < c.length; ++i) data[i] = f.data[i];
    const bool sync = c.type <= 240;
    if (sync) {
      c.data = data;
      c.pending = true;
    } else {
      decode(c, data);
    }
    if (f.len > c.length) return RxResult::kTooLong;
    return sync ? RxResult::kBuffered : RxResult::kApplied;
  }
  return RxResult::kNotPdo;
}

bool PdoEngine::apply_synchronous_rpdos() noexcept {
  bool any = false;
  for (Channel& c : rx_) {
    if (c.pending) {
      decode(c, c.data);
      c.pending = false;
      any = true;
    }
  }
  return any;
}

void PdoEngine::send(Channel& c, hal::Nanos now, FrameSink& out) noexcept {
  hal::CanFrame f;
  f.id = c.cob_id;
  f.len = c.length;
  const auto data = encode(c);
  for (std::size_t i = 0; i < 8; ++i) f.data[i] = data[i];
  f.timestamp = now;
  c.data = data;
  c.sent_once = true;
  c.last_sent = now;
  ++tx_count_;
  out.emit(f);
}

void PdoEngine::on_sync(hal::Nanos now, FrameSink& out) noexcept {
  for (Channel& c : tx_) {
    if (!c.valid || c.type > 240) continue;
    if (c.type == 0) {  // acyclic synchronous: on SYNC, when the data changed
      if (!c.sent_once || encode(c) != c.data) send(c, now, out);
      continue;
    }
    if (++c.sync_counter >= c.type) {
      c.sync_counter = 0;
      send(c, now, out);
    }
  }
}

void PdoEngine::poll_events(hal::Nanos now, FrameSink& out) noexcept {
  for (Channel& c : tx_) {
    if (!c.valid || c.type < 254) continue;
    if (c.sent_once && now - c.last_sent < c.inhibit) continue;
    const bool timer = c.event_timer > 0 && now - c.last_sent >= c.event_timer;
    if (!c.sent_once || timer || encode(c) != c.data) send(c, now, out);
  }
}

}  // namespace hip::sim::epos
