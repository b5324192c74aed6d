// firmware/model/crc32.hpp: CRC-32 as IEEE 802.3 / zlib define it (reflected polynomial
// 0xEDB88320, initial value and final XOR 0xFFFFFFFF; check value of "123456789" 0xCBF43926),
// so a record's CRC can be checked with Python's zlib.crc32. Table-driven, the table built at
// compile time; incremental: crc32(b, crc32(a)) == crc32(a + b).
#pragma once

#include <array>
#include <cstdint>
#include <span>

namespace hip::model {

namespace detail {
constexpr std::array<std::uint32_t, 256> make_crc32_table() noexcept {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[i] = c;
  }
  return t;
}
inline constexpr std::array<std::uint32_t, 256> kCrc32Table = make_crc32_table();
}  // namespace detail

constexpr std::uint32_t crc32(std::span<const std::uint8_t> data,
                              std::uint32_t previous = 0) noexcept {
  std::uint32_t c = previous ^ 0xFFFFFFFFu;
  for (std::uint8_t b : data) c = detail::kCrc32Table[(c ^ b) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

}  // namespace hip::model
