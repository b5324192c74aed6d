// hal/can_text.cpp: cansend and candump text (rules in the header, from can-utils lib.c).
#include "hal/can_text.hpp"

#include <charconv>
#include <cstdio>

namespace hip::hal {

namespace {

int hex_value(char c) noexcept {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

CanTextResult fail(std::string_view text, std::string_view why) {
  CanTextResult r;
  r.error = "frame '" + std::string(text) + "': " + std::string(why);
  return r;
}

constexpr char kHex[] = "0123456789ABCDEF";

}  // namespace

CanTextResult parse_cansend(std::string_view text) {
  const auto hash = text.find('#');
  if (hash == std::string_view::npos) return fail(text, "expected ID#DATA, e.g. 123#DEADBEEF");
  const std::string_view id_text = text.substr(0, hash);
  std::string_view rest = text.substr(hash + 1);
  if (id_text.size() != 3 && id_text.size() != 8) {
    return fail(text, "the id must be 3 hex digits (standard) or 8 (extended)");
  }
  std::uint32_t id = 0;
  for (char c : id_text) {
    const int v = hex_value(c);
    if (v < 0) return fail(text, "the id '" + std::string(id_text) + "' is not hexadecimal");
    id = id << 4 | static_cast<std::uint32_t>(v);
  }
  CanTextResult r;
  r.frame.extended = id_text.size() == 8;
  if (!r.frame.extended && id > kStdIdMask) return fail(text, "a standard id must be at most 7FF");
  if (r.frame.extended && id > kExtIdMask) {
    return fail(text, "an extended id must be at most 1FFFFFFF (error frames cannot be sent)");
  }
  r.frame.id = id;
  if (!rest.empty() && rest[0] == '#') return fail(text, "CAN FD frames (##) are not supported");
  if (!rest.empty() && (rest[0] == 'R' || rest[0] == 'r')) {
    r.frame.rtr = true;
    rest.remove_prefix(1);
    if (rest.size() == 1 && rest[0] >= '0' && rest[0] <= '8') {
      r.frame.len = static_cast<std::uint8_t>(rest[0] - '0');
    } else if (!rest.empty()) {
      return fail(text, "a remote frame takes at most a DLC digit 0..8 after R");
    }
    r.ok = true;
    return r;
  }
  std::size_t n = 0;
  std::size_t i = 0;
  while (i < rest.size()) {
    if (rest[i] == '.') {
      ++i;
      continue;
    }
    if (i + 1 >= rest.size()) return fail(text, "data bytes need two hex digits each");
    const int hi = hex_value(rest[i]);
    const int lo = hex_value(rest[i + 1]);
    if (hi < 0 || lo < 0) return fail(text, "the data is not hexadecimal");
    if (n == 8) return fail(text, "more than 8 data bytes");
    r.frame.data[n++] = static_cast<std::uint8_t>(hi << 4 | lo);
    i += 2;
  }
  r.frame.len = static_cast<std::uint8_t>(n);
  r.ok = true;
  return r;
}

std::size_t format_cansend(const CanFrame& f, std::span<char> out) noexcept {
  const std::size_t id_digits = f.extended ? 8 : 3;
  const std::size_t need = id_digits + 1 + (f.rtr ? (f.len ? 2 : 1) : 2u * f.len);
  if (out.size() < need || f.len > 8) return 0;
  std::size_t p = 0;
  for (std::size_t d = id_digits; d-- > 0;) out[p++] = kHex[(f.id >> (4 * d)) & 0xF];
  out[p++] = '#';
  if (f.rtr) {
    out[p++] = 'R';
    if (f.len) out[p++] = static_cast<char>('0' + f.len);
  } else {
    for (std::size_t i = 0; i < f.len; ++i) {
      out[p++] = kHex[f.data[i] >> 4];
      out[p++] = kHex[f.data[i] & 0xF];
    }
  }
  return p;
}

std::string format_cansend(const CanFrame& frame) {
  char buf[kCansendMaxChars];
  return std::string(buf, format_cansend(frame, buf));
}

std::string format_candump_log(const CanFrame& frame, Nanos wall_time, std::string_view channel) {
  const Nanos us = wall_time / 1000;
  char stamp[40];
  std::snprintf(stamp, sizeof stamp, "(%lld.%06lld) ", static_cast<long long>(us / 1'000'000),
                static_cast<long long>(us % 1'000'000));
  std::string line = stamp;
  line += channel;
  line += ' ';
  line += format_cansend(frame);
  return line;
}

CandumpParseResult parse_candump_log(std::string_view line) {
  CandumpParseResult r;
  auto failed = [&](std::string_view why) {
    r.error = "candump line '" + std::string(line) + "': " + std::string(why);
    return r;
  };
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.remove_suffix(1);
  if (line.size() < 2 || line[0] != '(') return failed("expected '(SECONDS.MICROS) CHANNEL FRAME'");
  const auto close = line.find(") ");
  if (close == std::string_view::npos) return failed("no ') ' after the timestamp");
  const std::string_view stamp = line.substr(1, close - 1);
  const auto dot = stamp.find('.');
  if (dot == std::string_view::npos || stamp.size() - dot - 1 != 6)
    return failed("the timestamp needs 6 decimals");
  long long sec = 0, usec = 0;
  auto p1 = std::from_chars(stamp.data(), stamp.data() + dot, sec);
  auto p2 = std::from_chars(stamp.data() + dot + 1, stamp.data() + stamp.size(), usec);
  if (p1.ec != std::errc() || p1.ptr != stamp.data() + dot || p2.ec != std::errc() ||
      p2.ptr != stamp.data() + stamp.size()) {
    return failed("the timestamp is not a number");
  }
  std::string_view rest = line.substr(close + 2);
  const auto sp = rest.find(' ');
  if (sp == std::string_view::npos || sp == 0)
    return failed("expected a channel and a frame after the timestamp");
  r.line.channel = std::string(rest.substr(0, sp));
  rest = rest.substr(sp + 1);
  const auto sp2 = rest.find(' ');
  const CanTextResult f = parse_cansend(rest.substr(0, sp2));
  if (!f.ok) return failed(f.error);
  r.line.frame = f.frame;
  r.line.wall_time = (sec * 1'000'000 + usec) * 1000;
  r.line.frame.timestamp = 0;
  r.ok = true;
  return r;
}

}  // namespace hip::hal
