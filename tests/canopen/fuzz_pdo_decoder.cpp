// tests/canopen/fuzz_pdo_decoder.cpp: libFuzzer target for the master's PDO decoder (and the
// mapping validation it runs first). Input: byte 0 = entry count (0..15, so invalid counts too),
// then 4 bytes per entry (index LE, sub, bits), then the frame payload (up to 15 bytes, so length
// errors too). Properties checked on every input: no crash or UB (run under the sanitizers);
// decode succeeds only if the payload length equals the mapping's byte count and the mapping
// validates; on failure the output is untouched; on success re-encoding the decoded fields in
// the same layout reproduces the payload byte for byte.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "firmware/canopen/pdo_codec.hpp"

namespace {

using namespace hip::canopen;

// Encodes TPDO values back with the same mapping (the codec's RPDO side has other objects, so
// this mirror is the oracle: fixed little-endian widths from the entries themselves).
bool reencode(const PdoMapping& m, const TpdoValues& v, std::uint8_t* out) {
  std::size_t at = 0;
  for (std::size_t i = 0; i < m.count; ++i) {
    const auto& e = m.entries[i];
    std::uint32_t raw = 0;
    if (e.object == od::kStatusword)
      raw = v.statusword;
    else if (e.object == od::kPositionActual)
      raw = static_cast<std::uint32_t>(v.position_actual);
    else if (e.object == od::kVelocityActual)
      raw = static_cast<std::uint32_t>(v.velocity_actual);
    else if (e.object == od::kTorqueActual)
      raw = static_cast<std::uint16_t>(v.torque_actual);
    else if (e.object == od::kModesOfOperationDisplay)
      raw = static_cast<std::uint8_t>(v.mode_display);
    else if (e.object == od::kFollowingErrorActual)
      raw = static_cast<std::uint32_t>(v.following_error);
    else
      return false;
    for (std::size_t b = 0; b < e.bits / 8u; ++b)
      out[at++] = static_cast<std::uint8_t>(raw >> (8 * b));
  }
  return true;
}

// Picks objects mostly from the ones the codec knows so the fuzzer reaches the decode paths.
ObjectAddress object_from(const std::uint8_t* p) {
  static constexpr std::array<ObjectAddress, 7> kKnown{
      od::kStatusword,   od::kPositionActual,          od::kVelocityActual,
      od::kTorqueActual, od::kModesOfOperationDisplay, od::kFollowingErrorActual,
      od::kControlword};
  if ((p[0] & 0x80) == 0) return kKnown[p[0] % kKnown.size()];
  return ObjectAddress{static_cast<std::uint16_t>(p[0] | (p[1] << 8)), p[2]};
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  PdoMapping m{};
  const std::size_t declared = data[0] & 0x0F;
  m.count = static_cast<std::uint8_t>(declared);
  std::size_t at = 1;
  for (std::size_t i = 0; i < declared && i < kMaxPdoEntries; ++i) {
    if (at + 4 > size) return 0;
    m.entries[i] = PdoEntry{object_from(data + at), data[at + 3]};
    at += 4;
  }
  if (declared > kMaxPdoEntries) at += 4 * (declared - kMaxPdoEntries);
  if (at > size) return 0;
  const std::size_t n = std::min<std::size_t>(size - at, 15);
  std::array<std::uint8_t, 15> payload{};
  std::memcpy(payload.data(), data + at, n);

  TpdoValues v{};
  v.statusword = 0xBEEF;
  v.present = 0x5A;
  const TpdoValues before = v;
  const PdoStatus st = decode_tpdo(m, std::span<const std::uint8_t>(payload.data(), n), v);
  const bool valid = validate_tpdo_mapping(m) == PdoStatus::kOk;
  if (st == PdoStatus::kOk) {
    if (!valid || n != m.bytes()) std::abort();
    std::array<std::uint8_t, 8> again{};
    if (!reencode(m, v, again.data())) std::abort();
    if (std::memcmp(again.data(), payload.data(), n) != 0) std::abort();
  } else {
    if (valid && n == m.bytes()) std::abort();
    if (v.statusword != before.statusword || v.position_actual != before.position_actual ||
        v.velocity_actual != before.velocity_actual || v.torque_actual != before.torque_actual ||
        v.mode_display != before.mode_display || v.following_error != before.following_error ||
        v.present != before.present) {
      std::abort();
    }
  }
  return 0;
}
