// firmware/port/linux/cli_checks.hpp: the numeric option checks every Linux executable of the
// project uses (hip-firmware, hip-sim, epos-sim, hipctl). CLI11's own Range and PositiveNumber
// let NaN through, since every comparison with NaN is false, and accept infinities: a NaN time
// then hung a wait loop, an infinite duration overflowed into a 3-cycle run. This check parses
// the text itself and refuses what is not a finite number in range, naming the value, so the
// executable prints one line and exits 2.
#pragma once

#include <CLI/CLI.hpp>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <string>

namespace hip::port {

inline std::string shortest(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

// A finite number in [lo, hi]; `note` (optional) is added to the message, e.g. "0 = until Ctrl-C".
inline CLI::Validator finite_in(double lo, double hi, const std::string& note = {}) {
  return CLI::Validator(
      [lo, hi, note](std::string& text) -> std::string {
        double v = 0;
        const char* first = text.data() + (!text.empty() && text.front() == '+' ? 1 : 0);
        const auto r = std::from_chars(first, text.data() + text.size(), v);
        const std::string tail = note.empty() ? std::string() : " (" + note + ")";
        if (text.empty() || r.ec != std::errc() || r.ptr != text.data() + text.size()) {
          return "'" + text + "' is not a number" + tail;
        }
        if (!std::isfinite(v)) return "'" + text + "' is not a finite number" + tail;
        if (v < lo || v > hi)
          return text + " is outside " + shortest(lo) + ".." + shortest(hi) + tail;
        return {};
      },
      "NUMBER in " + shortest(lo) + ".." + shortest(hi));
}

// Seconds a tool waits for an answer: a finite, positive time up to a day.
inline CLI::Validator timeout_seconds() { return finite_in(1e-3, 86400.0); }

}  // namespace hip::port
