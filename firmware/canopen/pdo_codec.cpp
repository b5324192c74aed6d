// firmware/canopen/pdo_codec.cpp: see pdo_codec.hpp. Little-endian packing per CiA 301 7.1.
#include "firmware/canopen/pdo_codec.hpp"

namespace hip::canopen {
namespace {

enum class TField : std::uint8_t {
  kNone,
  kStatusword,
  kPosition,
  kVelocity,
  kTorque,
  kMode,
  kFollowing
};
enum class RField : std::uint8_t {
  kNone,
  kControlword,
  kTorque,
  kPosition,
  kVelocity,
  kOffset,
  kMode
};

struct TInfo {
  TField field;
  std::uint8_t bits;
};
struct RInfo {
  RField field;
  std::uint8_t bits;
};

// By index (every mapped object here is sub-index 0): a switch the compiler turns into a few
// compares, since the decoder and the encoder look up every entry of every cyclic PDO.
constexpr TInfo tpdo_field(ObjectAddress a) noexcept {
  if (a.sub != 0) return {TField::kNone, 0};
  switch (a.index) {
    case od::kStatusword.index:
      return {TField::kStatusword, 16};
    case od::kPositionActual.index:
      return {TField::kPosition, 32};
    case od::kVelocityActual.index:
      return {TField::kVelocity, 32};
    case od::kTorqueActual.index:
      return {TField::kTorque, 16};
    case od::kModesOfOperationDisplay.index:
      return {TField::kMode, 8};
    case od::kFollowingErrorActual.index:
      return {TField::kFollowing, 32};
    default:
      return {TField::kNone, 0};
  }
}

constexpr RInfo rpdo_field(ObjectAddress a) noexcept {
  if (a.sub != 0) return {RField::kNone, 0};
  switch (a.index) {
    case od::kControlword.index:
      return {RField::kControlword, 16};
    case od::kTargetTorque.index:
      return {RField::kTorque, 16};
    case od::kTargetPosition.index:
      return {RField::kPosition, 32};
    case od::kTargetVelocity.index:
      return {RField::kVelocity, 32};
    case od::kTorqueOffset.index:
      return {RField::kOffset, 16};
    case od::kModesOfOperation.index:
      return {RField::kMode, 8};
    default:
      return {RField::kNone, 0};
  }
}

// Every object above is sub-index 0: the switches rely on it.
static_assert(od::kStatusword.sub == 0 && od::kPositionActual.sub == 0 &&
              od::kVelocityActual.sub == 0 && od::kTorqueActual.sub == 0 &&
              od::kModesOfOperationDisplay.sub == 0 && od::kFollowingErrorActual.sub == 0 &&
              od::kControlword.sub == 0 && od::kTargetTorque.sub == 0 &&
              od::kTargetPosition.sub == 0 && od::kTargetVelocity.sub == 0 &&
              od::kTorqueOffset.sub == 0 && od::kModesOfOperation.sub == 0);

template <typename Lookup>
PdoStatus validate(const PdoMapping& m, Lookup lookup) noexcept {
  if (m.count > kMaxPdoEntries) return PdoStatus::kMappingTooLong;
  std::uint32_t bits = 0;
  for (std::size_t i = 0; i < m.count; ++i) {
    const PdoEntry& e = m.entries[i];
    if (e.bits % 8 != 0) return PdoStatus::kNotByteAligned;
    const auto info = lookup(e.object);
    if (info.bits == 0) return PdoStatus::kUnsupportedObject;
    if (info.bits != e.bits) return PdoStatus::kWrongObjectLength;
    for (std::size_t j = 0; j < i; ++j) {
      if (m.entries[j].object == e.object) return PdoStatus::kDuplicateObject;
    }
    bits += e.bits;
  }
  if (bits > 64) return PdoStatus::kMappingTooLong;
  return PdoStatus::kOk;
}

// Every mapped object is 1, 2 or 4 bytes (the tables above): one case each, so that the compiler
// reads and writes whole halfwords and words where it may instead of a loop over bytes.
std::uint32_t get_le(const std::uint8_t* d, std::size_t n) noexcept {
  switch (n) {
    case 1:
      return d[0];
    case 2:
      return std::uint32_t{d[0]} | std::uint32_t{d[1]} << 8;
    default:
      return std::uint32_t{d[0]} | std::uint32_t{d[1]} << 8 | std::uint32_t{d[2]} << 16 |
             std::uint32_t{d[3]} << 24;
  }
}

void put_le(std::uint8_t* d, std::size_t n, std::uint32_t v) noexcept {
  d[0] = static_cast<std::uint8_t>(v);
  if (n == 1) return;
  d[1] = static_cast<std::uint8_t>(v >> 8);
  if (n == 2) return;
  d[2] = static_cast<std::uint8_t>(v >> 16);
  d[3] = static_cast<std::uint8_t>(v >> 24);
}

}  // namespace

PdoStatus validate_tpdo_mapping(const PdoMapping& m) noexcept { return validate(m, tpdo_field); }
PdoStatus validate_rpdo_mapping(const PdoMapping& m) noexcept { return validate(m, rpdo_field); }

PdoStatus decode_tpdo(const PdoMapping& m, std::span<const std::uint8_t> data,
                      TpdoValues& out) noexcept {
  const PdoStatus v = validate_tpdo_mapping(m);
  if (v != PdoStatus::kOk) return v;
  return decode_validated_tpdo(m, data, out);
}

PdoStatus decode_validated_tpdo(const PdoMapping& m, std::span<const std::uint8_t> data,
                                TpdoValues& out) noexcept {
  if (data.size() != m.bytes()) return PdoStatus::kLengthMismatch;
  TpdoValues r = out;
  r.present = 0;
  std::size_t at = 0;
  for (std::size_t i = 0; i < m.count; ++i) {
    const std::size_t n = m.entries[i].bits / 8;
    const std::uint32_t raw = get_le(data.data() + at, n);
    at += n;
    switch (tpdo_field(m.entries[i].object).field) {
      case TField::kStatusword:
        r.statusword = static_cast<std::uint16_t>(raw);
        r.present |= TpdoValues::kStatusword;
        break;
      case TField::kPosition:
        r.position_actual = static_cast<std::int32_t>(raw);
        r.present |= TpdoValues::kPositionActual;
        break;
      case TField::kVelocity:
        r.velocity_actual = static_cast<std::int32_t>(raw);
        r.present |= TpdoValues::kVelocityActual;
        break;
      case TField::kTorque:
        r.torque_actual = static_cast<std::int16_t>(static_cast<std::uint16_t>(raw));
        r.present |= TpdoValues::kTorqueActual;
        break;
      case TField::kMode:
        r.mode_display = static_cast<std::int8_t>(static_cast<std::uint8_t>(raw));
        r.present |= TpdoValues::kModeDisplay;
        break;
      case TField::kFollowing:
        r.following_error = static_cast<std::int32_t>(raw);
        r.present |= TpdoValues::kFollowingError;
        break;
      case TField::kNone:
        return PdoStatus::kUnsupportedObject;  // excluded by validate
    }
  }
  out = r;
  return PdoStatus::kOk;
}

PdoStatus encode_rpdo(const PdoMapping& m, const RpdoValues& in, hal::CanFrame& out) noexcept {
  const PdoStatus v = validate_rpdo_mapping(m);
  if (v != PdoStatus::kOk) return v;
  return encode_validated_rpdo(m, in, out);
}

PdoStatus encode_validated_rpdo(const PdoMapping& m, const RpdoValues& in,
                                hal::CanFrame& out) noexcept {
  std::size_t at = 0;
  std::uint8_t* d = out.data.data();
  for (std::size_t i = 0; i < m.count; ++i) {
    const std::size_t n = m.entries[i].bits / 8;
    std::uint32_t raw = 0;
    switch (rpdo_field(m.entries[i].object).field) {
      case RField::kControlword:
        raw = in.controlword;
        break;
      case RField::kTorque:
        raw = static_cast<std::uint16_t>(in.target_torque);
        break;
      case RField::kPosition:
        raw = static_cast<std::uint32_t>(in.target_position);
        break;
      case RField::kVelocity:
        raw = static_cast<std::uint32_t>(in.target_velocity);
        break;
      case RField::kOffset:
        raw = static_cast<std::uint16_t>(in.torque_offset);
        break;
      case RField::kMode:
        raw = static_cast<std::uint8_t>(in.modes_of_operation);
        break;
      case RField::kNone:
        return PdoStatus::kUnsupportedObject;
    }
    put_le(d + at, n, raw);
    at += n;
  }
  for (std::size_t i = at; i < out.data.size(); ++i) d[i] = 0;
  out.len = static_cast<std::uint8_t>(at);
  out.rtr = false;
  out.extended = false;
  return PdoStatus::kOk;
}

}  // namespace hip::canopen
