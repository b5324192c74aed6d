// firmware/model/param_record.hpp: the binary parameter record, what the TOML parameter file
// (params_toml.hpp) becomes on its way to the MCU: hipctl encodes it, the controller node checks
// it fully before storing it (param_store.hpp) and decodes it at boot. Fixed layout, little-endian,
// no heap, no exceptions (the MCU decodes it).
//
// Layout (offsets in bytes; all fields little-endian):
//    0  u32  magic 0x50504948 ("HIPP" in memory order)
//    4  u16  format version (kRecordVersion)
//    6  u16  header size (kRecordHeaderBytes)
//    8  u32  payload length in bytes (kRecordPayloadBytes for this version)
//   12  u32  CRC-32 (crc32.hpp) of the payload
//   16       payload: every field of Parameters<double> as an IEEE-754 binary64, in the order of
//            visit_record_fields below (the TOML file's order; [gains] last: kp, ki, kd,
//            derivative cutoff of motor 1, then of motors 2 and 3), then encoder.counts_per_turn
//            as an i32 and a u32 of flags (bit 0: brake.fitted; bit 1: gains.given; bit 2:
//            gains.feedforward; bit 3: encoder.absolute; the other bits must be 0): 156 doubles
//            and two integers, 1256 bytes
// Doubles, not the MCU's float: the record must read back as the same TOML (hipctl params read)
// and the host-side figures must not depend on which way a file reached the node.
// A field added to Parameters is a new format version (visit_record_fields lists every field;
// cast_parameters' static_assert catches a struct that grew).
//
// Versions. 2 (written) added the tuned gains. 1 (read, never written) is version 2 without the
// 12 gain doubles and with only flag bit 0: 144 doubles, 1160 payload bytes. A version 1 record
// decodes as its parameters with gains.given = false, which is exactly what the version 1
// firmware did with it (gains derived from the bandwidth), so a rig keeps booting on its stored
// record after a firmware update instead of being locked until it is uploaded again; any other
// version is refused.
// decode_record refuses, in this order: a buffer shorter than the header or the record
// (kTooShort), a wrong magic (kBadMagic), a format version other than kRecordVersion (kVersion), a
// header size or payload length other than this version's (kLength), a CRC that does not match
// (kCrc), a value outside its range or a body that is not physical (kValue, with the
// parameter_checks.hpp finding).
#pragma once

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string_view>

#include "firmware/model/crc32.hpp"
#include "firmware/model/parameter_checks.hpp"
#include "firmware/model/parameters.hpp"

namespace hip::model {

inline constexpr std::uint32_t kRecordMagic = 0x50504948u;
inline constexpr std::uint16_t kRecordVersion = 2;
inline constexpr std::uint16_t kRecordVersionNoGains = 1;
inline constexpr std::size_t kRecordHeaderBytes = 16;
inline constexpr std::size_t kRecordGainDoubles = 12;
inline constexpr std::size_t kRecordDoubles = 144 + kRecordGainDoubles;
inline constexpr std::size_t kRecordIntegerBytes = 8;  // counts_per_turn, flags
inline constexpr std::size_t kRecordPayloadBytes = kRecordDoubles * 8 + kRecordIntegerBytes;
inline constexpr std::size_t kRecordV1PayloadBytes =
    (kRecordDoubles - kRecordGainDoubles) * 8 + kRecordIntegerBytes;
inline constexpr std::uint32_t kFlagBrakeFitted = 1u << 0;
inline constexpr std::uint32_t kFlagGainsGiven = 1u << 1;
inline constexpr std::uint32_t kFlagFeedforward = 1u << 2;
// Not a layout change: a version 2 record written before it has the bit clear, which is what the
// paper's rig has (incremental encoders).
inline constexpr std::uint32_t kFlagEncoderAbsolute = 1u << 3;
inline constexpr std::size_t kRecordBytes = kRecordHeaderBytes + kRecordPayloadBytes;

using RecordBytes = std::array<std::uint8_t, kRecordBytes>;

enum class RecordStatus : std::uint8_t {
  kOk = 0,
  kTooShort = 1,
  kBadMagic = 2,
  kVersion = 3,
  kLength = 4,
  kCrc = 5,
  kValue = 6,
};

constexpr std::string_view record_status_name(RecordStatus s) noexcept {
  switch (s) {
    case RecordStatus::kOk:
      return "ok";
    case RecordStatus::kTooShort:
      return "record truncated";
    case RecordStatus::kBadMagic:
      return "not a parameter record (magic)";
    case RecordStatus::kVersion:
      return "incompatible format version";
    case RecordStatus::kLength:
      return "wrong header size or payload length for its version";
    case RecordStatus::kCrc:
      return "CRC mismatch (corrupt record)";
    case RecordStatus::kValue:
      return "a value out of range or not physical";
  }
  return "unknown record status";
}

struct RecordResult {
  RecordStatus status = RecordStatus::kOk;
  std::uint16_t version = 0;  // as the header gives it (kVersion: the record's own)
  ParamCheck check{};         // kValue: which parameter and why
  bool ok() const noexcept { return status == RecordStatus::kOk; }
};

// Every double of the record in its order; `P` is Parameters<double> or its const. `gains`
// false: version 1's fields (no gains).
template <typename P, typename F>
constexpr void visit_record_fields(P& p, F&& f, bool gains = true) {
  auto body = [&f](auto& b) {
    f(b.mass);
    for (int i = 0; i < 3; ++i) f(b.com(i));
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) f(b.inertia(r, c));
  };
  f(p.supply_voltage);
  f(p.current_limit);
  for (int i = 0; i < 3; ++i) f(p.gravity(i));
  auto& g = p.geometry;
  f(g.l1), f(g.l2), f(g.l3), f(g.l4), f(g.width), f(g.thickness), f(g.density);
  for (std::size_t i = 0; i < 3; ++i) body(p.proximal[i]);
  for (std::size_t i = 0; i < 3; ++i) body(p.distal[i]);
  body(p.platform);
  body(p.payload);
  for (auto& d : p.drive)
    f(d.rotor_inertia), f(d.gear_ratio), f(d.gear_efficiency), f(d.viscous), f(d.coulomb);
  auto& m = p.motor;
  f(m.resistance), f(m.inductance), f(m.torque_constant), f(m.nominal_current), f(m.nominal_torque);
  f(m.stall_torque), f(m.no_load_speed), f(m.no_load_current), f(m.nominal_voltage);
  f(m.thermal_time_constant_winding);
  f(p.brake.holding_torque), f(p.brake.engage_time), f(p.brake.release_time);
  if (!gains) return;
  for (auto& a : p.gains.axis) f(a.kp), f(a.ki), f(a.kd), f(a.derivative_cutoff_hz);
}

namespace detail {
inline void put_le(std::uint8_t* out, std::uint64_t v, int bytes) noexcept {
  for (int i = 0; i < bytes; ++i) out[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline std::uint64_t get_le(const std::uint8_t* in, int bytes) noexcept {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= std::uint64_t{in[i]} << (8 * i);
  return v;
}
}  // namespace detail

// The record of `p` (not checked here: the encoder is the host, which loaded `p` through the
// checks).
inline RecordBytes encode_record(const Parameters<double>& given) noexcept {
  RecordBytes out{};
  Parameters<double> p = given;
  if (!p.gains.given) p.gains = TunedGains<double>{};  // gains not in force are stored as zeros
  std::uint8_t* w = out.data() + kRecordHeaderBytes;
  visit_record_fields(p, [&w](const double& v) {
    detail::put_le(w, std::bit_cast<std::uint64_t>(v), 8);
    w += 8;
  });
  detail::put_le(w, static_cast<std::uint32_t>(p.encoder.counts_per_turn), 4);
  const std::uint32_t flags = (p.brake.fitted ? kFlagBrakeFitted : 0u) |
                              (p.gains.given ? kFlagGainsGiven : 0u) |
                              (p.gains.given && p.gains.feedforward ? kFlagFeedforward : 0u) |
                              (p.encoder.absolute ? kFlagEncoderAbsolute : 0u);
  detail::put_le(w + 4, flags, 4);
  detail::put_le(out.data(), kRecordMagic, 4);
  detail::put_le(out.data() + 4, kRecordVersion, 2);
  detail::put_le(out.data() + 6, kRecordHeaderBytes, 2);
  detail::put_le(out.data() + 8, kRecordPayloadBytes, 4);
  const std::uint32_t crc =
      crc32(std::span<const std::uint8_t>(out.data() + kRecordHeaderBytes, kRecordPayloadBytes));
  detail::put_le(out.data() + 12, crc, 4);
  return out;
}

// Checks `bytes` fully (layout, CRC, every range and physical check) and only then writes `out`.
inline RecordResult decode_record(std::span<const std::uint8_t> bytes,
                                  Parameters<double>& out) noexcept {
  RecordResult r;
  auto refuse = [&r](RecordStatus s) {
    r.status = s;
    return r;
  };
  if (bytes.size() < kRecordHeaderBytes) return refuse(RecordStatus::kTooShort);
  const std::uint8_t* h = bytes.data();
  if (detail::get_le(h, 4) != kRecordMagic) return refuse(RecordStatus::kBadMagic);
  r.version = static_cast<std::uint16_t>(detail::get_le(h + 4, 2));
  if (r.version != kRecordVersion && r.version != kRecordVersionNoGains)
    return refuse(RecordStatus::kVersion);
  const bool v2 = r.version == kRecordVersion;
  const std::size_t payload_bytes = v2 ? kRecordPayloadBytes : kRecordV1PayloadBytes;
  const std::uint64_t header = detail::get_le(h + 6, 2), payload = detail::get_le(h + 8, 4);
  if (header != kRecordHeaderBytes || payload != payload_bytes)
    return refuse(RecordStatus::kLength);
  if (bytes.size() < kRecordHeaderBytes + payload_bytes) return refuse(RecordStatus::kTooShort);
  const std::span<const std::uint8_t> body = bytes.subspan(kRecordHeaderBytes, payload_bytes);
  if (crc32(body) != detail::get_le(h + 12, 4)) return refuse(RecordStatus::kCrc);
  Parameters<double> p{};
  const std::uint8_t* rd = body.data();
  visit_record_fields(
      p,
      [&rd](double& v) {
        v = std::bit_cast<double>(detail::get_le(rd, 8));
        rd += 8;
      },
      v2);
  p.encoder.counts_per_turn =
      static_cast<std::int32_t>(static_cast<std::uint32_t>(detail::get_le(rd, 4)));
  const std::uint64_t flags = detail::get_le(rd + 4, 4);
  const std::uint64_t known =
      v2 ? (kFlagBrakeFitted | kFlagGainsGiven | kFlagFeedforward | kFlagEncoderAbsolute)
         : kFlagBrakeFitted;
  if ((flags & ~known) != 0) return refuse(RecordStatus::kValue);
  p.brake.fitted = (flags & kFlagBrakeFitted) != 0;
  p.encoder.absolute = (flags & kFlagEncoderAbsolute) != 0;
  p.gains.given = (flags & kFlagGainsGiven) != 0;
  p.gains.feedforward = !p.gains.given || (flags & kFlagFeedforward) != 0;
  for (const AxisGains<double>& a : p.gains.axis) {  // gains not in force are stored as zeros
    if (!p.gains.given && (a.kp != 0 || a.ki != 0 || a.kd != 0 || a.derivative_cutoff_hz != 0))
      return refuse(RecordStatus::kValue);
  }
  r.check = check_parameters(p);
  if (!r.check.ok()) return refuse(RecordStatus::kValue);
  out = p;
  return r;
}

}  // namespace hip::model
