// host_tools/hipctl/sdo_value.hpp: typed object values for `sdo` and `config`: the CiA 301
// basic types a drive's object dictionary uses (UNSIGNED8/16/32, INTEGER8/16/32, VISIBLE_STRING)
// as the bytes an SDO moves (little-endian, CiA 301 7.1.3) and as text.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace hip::tools {

enum class SdoType : std::uint8_t { kU8, kU16, kU32, kI8, kI16, kI32, kStr };

std::string_view sdo_type_name(SdoType t) noexcept;  // "u8", ..., "str"
std::optional<SdoType> parse_sdo_type(std::string_view name) noexcept;
std::size_t sdo_type_size(SdoType t) noexcept;  // 0 for str

// Text -> bytes. Integers in decimal or 0x-hex, range-checked for the type; throws BadInput
// naming `what`, the text and the range.
std::vector<std::uint8_t> encode_sdo_value(std::string_view what, SdoType t, std::string_view text);
// Bytes -> text: decimal integers (hex when `hex`), strings as they are. Throws Failure when the
// length does not match the type (the drive answered with another size).
std::string decode_sdo_value(SdoType t, const std::vector<std::uint8_t>& data, bool hex = false);

}  // namespace hip::tools
