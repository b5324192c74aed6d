// firmware/canopen/pdo_codec.hpp: mapping-driven PDO encode/decode (CiA 301 7.4.7, 7.5.2.36).
// A mapping is the list that 16xx/1Axx hold: (index, sub, length in bits) packed little-endian in
// order. The codec knows the few EPOS4 objects the master exchanges (controlword, target torque,
// ... on the RPDO side; statusword, position actual, ... on the TPDO side) and refuses anything
// else, so a mapping that the master cannot interpret is rejected at configuration time, not
// silently skipped in the cycle. A frame whose length differs from the mapping's byte count is
// rejected (the drive would raise EMCY 0x8210/0x8220 for the same error on its side).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "firmware/canopen/epos4_objects.hpp"
#include "hal/can.hpp"

namespace hip::canopen {

struct PdoEntry {
  ObjectAddress object{};
  std::uint8_t bits = 0;
  friend constexpr bool operator==(PdoEntry, PdoEntry) = default;
};

inline constexpr std::size_t kMaxPdoEntries = 8;

struct PdoMapping {
  std::array<PdoEntry, kMaxPdoEntries> entries{};
  std::uint8_t count = 0;

  constexpr std::uint32_t total_bits() const noexcept {
    std::uint32_t b = 0;
    for (std::size_t i = 0; i < count && i < kMaxPdoEntries; ++i) b += entries[i].bits;
    return b;
  }
  constexpr std::uint8_t bytes() const noexcept {
    return static_cast<std::uint8_t>((total_bits() + 7) / 8);
  }
};

enum class PdoStatus : std::uint8_t {
  kOk,
  kLengthMismatch,     // frame length differs from the mapping's byte count
  kMappingTooLong,     // more than 64 bits or more than 8 entries
  kUnsupportedObject,  // the codec has no field for this object
  kWrongObjectLength,  // entry length differs from the object's type length
  kNotByteAligned,     // entries must be whole bytes
  kDuplicateObject,    // one object mapped twice: which copy is the value? refused
};

constexpr std::string_view pdo_status_name(PdoStatus s) noexcept {
  switch (s) {
    case PdoStatus::kOk:
      return "ok";
    case PdoStatus::kLengthMismatch:
      return "PDO length does not match its mapping";
    case PdoStatus::kMappingTooLong:
      return "PDO mapping exceeds 8 bytes or 8 entries";
    case PdoStatus::kUnsupportedObject:
      return "object not supported by the PDO codec";
    case PdoStatus::kWrongObjectLength:
      return "mapped length differs from the object's type";
    case PdoStatus::kNotByteAligned:
      return "mapped object not byte aligned";
    case PdoStatus::kDuplicateObject:
      return "object mapped more than once";
  }
  return "unknown PDO status";
}

// Values the drive reports (TPDO side). `present` has one bit per field that the last decode set.
struct TpdoValues {
  enum Field : std::uint8_t {
    kStatusword = 1u << 0,
    kPositionActual = 1u << 1,
    kVelocityActual = 1u << 2,
    kTorqueActual = 1u << 3,
    kModeDisplay = 1u << 4,
    kFollowingError = 1u << 5,
  };
  std::uint16_t statusword = 0;
  std::int32_t position_actual = 0;  // counts
  std::int32_t velocity_actual = 0;  // rpm
  std::int16_t torque_actual = 0;    // per mille
  std::int8_t mode_display = 0;
  std::int32_t following_error = 0;  // counts
  std::uint8_t present = 0;
};

// Values the master commands (RPDO side).
struct RpdoValues {
  std::uint16_t controlword = 0;
  std::int16_t target_torque = 0;    // per mille
  std::int32_t target_position = 0;  // counts
  std::int32_t target_velocity = 0;  // rpm
  std::int16_t torque_offset = 0;    // per mille
  std::int8_t modes_of_operation = 0;
};

// Checks a mapping once (at configuration time) against the codec's object set.
PdoStatus validate_tpdo_mapping(const PdoMapping& m) noexcept;
PdoStatus validate_rpdo_mapping(const PdoMapping& m) noexcept;

// Decodes `data` by `m` into `out` (fields not in the mapping are left untouched; `present` is
// replaced). On any error `out` is unchanged.
PdoStatus decode_tpdo(const PdoMapping& m, std::span<const std::uint8_t> data,
                      TpdoValues& out) noexcept;

// Encodes the mapped fields of `in` into `out.data` and sets `out.len`; id is left to the caller.
PdoStatus encode_rpdo(const PdoMapping& m, const RpdoValues& in, hal::CanFrame& out) noexcept;

// The same for a mapping already checked by validate_*_mapping (the master checks its layout
// once at construction): the cycle does not check a constant mapping again for every frame.
PdoStatus decode_validated_tpdo(const PdoMapping& m, std::span<const std::uint8_t> data,
                                TpdoValues& out) noexcept;
PdoStatus encode_validated_rpdo(const PdoMapping& m, const RpdoValues& in,
                                hal::CanFrame& out) noexcept;

}  // namespace hip::canopen
