// host_tools/hipctl/parse.hpp: strict parsing of command-line values. Every failure throws
// BadInput with a message that names the argument and the offending text, so hipctl prints one
// line and exits 2 (cli_error.hpp).
#pragma once

#include <fmt/core.h>

#include <array>
#include <charconv>
#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include "host_tools/hipctl/cli_error.hpp"

namespace hip::tools {

inline double parse_double(std::string_view what, std::string_view text) {
  double v = 0;
  const char* first = text.data();
  const char* last = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(first, last, v);
  if (text.empty() || ec != std::errc{} || ptr != last) {
    throw BadInput(fmt::format("{}: '{}' is not a number", what, text));
  }
  if (!std::isfinite(v)) throw BadInput(fmt::format("{}: '{}' is not finite", what, text));
  return v;
}

inline long parse_integer(std::string_view what, std::string_view text, int base = 10) {
  long v = 0;
  std::string_view t = text;
  if (base == 0) {
    base = 10;
    if (t.size() > 2 && t[0] == '0' && (t[1] == 'x' || t[1] == 'X')) {
      base = 16;
      t.remove_prefix(2);
    }
  }
  auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v, base);
  if (t.empty() || ec != std::errc{} || ptr != t.data() + t.size()) {
    throw BadInput(fmt::format("{}: '{}' is not an integer", what, text));
  }
  return v;
}

// Three numbers, either as three separate arguments or as one "a,b,c" argument.
inline std::array<double, 3> parse_triple(std::string_view what,
                                          const std::vector<std::string>& args) {
  std::vector<std::string> parts;
  if (args.size() == 1) {
    std::string_view s = args[0];
    while (true) {
      auto comma = s.find(',');
      parts.emplace_back(s.substr(0, comma));
      if (comma == std::string_view::npos) break;
      s.remove_prefix(comma + 1);
    }
  } else {
    parts = args;
  }
  if (parts.size() != 3) {
    throw BadInput(fmt::format("{}: expected 3 values, got {}", what, parts.size()));
  }
  std::array<double, 3> out{};
  for (int i = 0; i < 3; ++i) {
    out[i] = parse_double(fmt::format("{} value {}", what, i + 1), parts[i]);
  }
  return out;
}

}  // namespace hip::tools
