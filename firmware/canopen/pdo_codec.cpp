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

constexpr TInfo tpdo_field(ObjectAddress a) noexcept {
  if (a == od::kStatusword) return {TField::kStatusword, 16};
  if (a == od::kPositionActual) return {TField::kPosition, 32};
  if (a == od::kVelocityActual) return {TField::kVelocity, 32};
  if (a == od::kTorqueActual) return {TField::kTorque, 16};
  if (a == od::kModesOfOperationDisplay) return {TField::kMode, 8};
  if (a == od::kFollowingErrorActual) return {TField::kFollowing, 32};
  return {TField::kNone, 0};
}

constexpr RInfo rpdo_field(ObjectAddress a) noexcept {
  if (a == od::kControlword) return {RField::kControlword, 16};
  if (a == od::kTargetTorque) return {RField::kTorque, 16};
  if (a == od::kTargetPosition) return {RField::kPosition, 32};
  if (a == od::kTargetVelocity) return {RField::kVelocity, 32};
  if (a == od::kTorqueOffset) return {RField::kOffset, 16};
  if (a == od::kModesOfOperation) return {RField::kMode, 8};
  return {RField::kNone, 0};
}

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

std::uint32_t get_le(std::span<const std::uint8_t> d, std::size_t at, std::size_t n) noexcept {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < n; ++i) v |= std::uint32_t{d[at + i]} << (8 * i);
  return v;
}

void put_le(std::uint8_t* d, std::size_t at, std::size_t n, std::uint32_t v) noexcept {
  for (std::size_t i = 0; i < n; ++i) d[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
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
    const std::uint32_t raw = get_le(data, at, n);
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
    put_le(d, at, n, raw);
    at += n;
  }
  for (std::size_t i = at; i < out.data.size(); ++i) d[i] = 0;
  out.len = static_cast<std::uint8_t>(at);
  out.rtr = false;
  out.extended = false;
  return PdoStatus::kOk;
}

}  // namespace hip::canopen
