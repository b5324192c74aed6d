// host_tools/hipctl/sdo_value.cpp: see sdo_value.hpp.
#include "host_tools/hipctl/sdo_value.hpp"

#include <fmt/core.h>

#include "host_tools/hipctl/cli_error.hpp"

namespace hip::tools {

std::string_view sdo_type_name(SdoType t) noexcept {
  switch (t) {
    case SdoType::kU8:
      return "u8";
    case SdoType::kU16:
      return "u16";
    case SdoType::kU32:
      return "u32";
    case SdoType::kI8:
      return "i8";
    case SdoType::kI16:
      return "i16";
    case SdoType::kI32:
      return "i32";
    case SdoType::kStr:
      return "str";
  }
  return "?";
}

std::optional<SdoType> parse_sdo_type(std::string_view name) noexcept {
  for (SdoType t : {SdoType::kU8, SdoType::kU16, SdoType::kU32, SdoType::kI8, SdoType::kI16,
                    SdoType::kI32, SdoType::kStr}) {
    if (sdo_type_name(t) == name) return t;
  }
  return std::nullopt;
}

std::size_t sdo_type_size(SdoType t) noexcept {
  switch (t) {
    case SdoType::kU8:
    case SdoType::kI8:
      return 1;
    case SdoType::kU16:
    case SdoType::kI16:
      return 2;
    case SdoType::kU32:
    case SdoType::kI32:
      return 4;
    case SdoType::kStr:
      return 0;
  }
  return 0;
}

namespace {

bool is_signed(SdoType t) { return t == SdoType::kI8 || t == SdoType::kI16 || t == SdoType::kI32; }

// Parses decimal (optionally signed) or 0x-hex into a 64-bit value; false on junk.
bool parse_i64(std::string_view text, long long& out) {
  bool neg = false;
  std::string_view t = text;
  if (!t.empty() && (t[0] == '-' || t[0] == '+')) {
    neg = t[0] == '-';
    t.remove_prefix(1);
  }
  int base = 10;
  if (t.size() > 2 && t[0] == '0' && (t[1] == 'x' || t[1] == 'X')) {
    base = 16;
    t.remove_prefix(2);
  }
  if (t.empty() || t.size() > 16) return false;
  unsigned long long v = 0;
  for (char c : t) {
    int d = -1;
    if (c >= '0' && c <= '9')
      d = c - '0';
    else if (base == 16 && c >= 'a' && c <= 'f')
      d = c - 'a' + 10;
    else if (base == 16 && c >= 'A' && c <= 'F')
      d = c - 'A' + 10;
    if (d < 0) return false;
    v = v * static_cast<unsigned>(base) + static_cast<unsigned>(d);
    if (v > 0xFFFFFFFFFFull) return false;
  }
  out = neg ? -static_cast<long long>(v) : static_cast<long long>(v);
  return true;
}

}  // namespace

std::vector<std::uint8_t> encode_sdo_value(std::string_view what, SdoType t,
                                           std::string_view text) {
  if (t == SdoType::kStr) return {text.begin(), text.end()};
  const std::size_t n = sdo_type_size(t);
  long long lo = 0;
  long long hi = 0;
  if (is_signed(t)) {
    hi = (1LL << (8 * n - 1)) - 1;
    lo = -hi - 1;
  } else {
    hi = static_cast<long long>((1ULL << (8 * n)) - 1);
  }
  long long v = 0;
  if (!parse_i64(text, v)) {
    throw BadInput(fmt::format("{}: '{}' is not an integer", what, text));
  }
  if (v < lo || v > hi) {
    throw BadInput(
        fmt::format("{}: {} is outside the {} range {}..{}", what, text, sdo_type_name(t), lo, hi));
  }
  std::vector<std::uint8_t> out(n);
  const auto u = static_cast<unsigned long long>(v);
  for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<std::uint8_t>(u >> (8 * i));
  return out;
}

std::string decode_sdo_value(SdoType t, const std::vector<std::uint8_t>& data, bool hex) {
  if (t == SdoType::kStr) return {data.begin(), data.end()};
  const std::size_t n = sdo_type_size(t);
  if (data.size() != n) {
    throw Failure(fmt::format("the drive answered {} byte(s), a {} has {}", data.size(),
                              sdo_type_name(t), n));
  }
  unsigned long long u = 0;
  for (std::size_t i = 0; i < n; ++i) u |= static_cast<unsigned long long>(data[i]) << (8 * i);
  if (hex) return fmt::format("0x{:0{}X}", u, 2 * n);
  if (is_signed(t)) {
    const unsigned long long sign = 1ULL << (8 * n - 1);
    const long long v = static_cast<long long>(u ^ sign) - static_cast<long long>(sign);
    return fmt::format("{}", v);
  }
  return fmt::format("{}", u);
}

}  // namespace hip::tools
