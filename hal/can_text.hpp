// hal/can_text.hpp: CAN frames as text, in can-utils' syntax so habits and tools carry over:
//   cansend frames     123#DEADBEEF   1F334455#00   123#R   123#R3   123#11.22.33
//   candump log lines  (1700000000.123456) vcan0 123#DEADBEEF      (candump -l / -L)
// Rules follow can-utils lib.c (parse_canframe, sprint_canframe): a standard id is exactly 3
// hex digits, an extended id exactly 8; data is up to 8 bytes of 2 hex digits, optionally
// separated by '.'; "R" marks a remote frame, optionally followed by its DLC. Output is upper
// case, the data undotted, as candump writes it. CAN FD ("##") and error-frame ids are refused
// with a reason. Shared by hipctl, the simulator's and the recorder's logs.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <string_view>

#include "hal/can.hpp"

namespace hip::hal {

struct CanTextResult {
  bool ok = false;
  CanFrame frame{};
  std::string error;  // one line naming the problem when !ok
};

CanTextResult parse_cansend(std::string_view text);

// Longest cansend text of a classical frame: 8 id digits, '#', 16 data digits.
inline constexpr std::size_t kCansendMaxChars = 25;

// Writes the frame's cansend text into `out` (no terminator); returns the length, or 0 when
// `out` is shorter than needed. Allocation-free, for loggers in a cycle.
std::size_t format_cansend(const CanFrame& frame, std::span<char> out) noexcept;
std::string format_cansend(const CanFrame& frame);

// "(SECONDS.MICROS) CHANNEL FRAME"; `wall_time` in nanoseconds since the Unix epoch.
std::string format_candump_log(const CanFrame& frame, Nanos wall_time, std::string_view channel);

struct CandumpLine {
  Nanos wall_time = 0;  // microsecond resolution, as candump writes it
  std::string channel;
  CanFrame frame{};
};

struct CandumpParseResult {
  bool ok = false;
  CandumpLine line{};
  std::string error;
};

// Parses one candump log line (trailing flags after the frame, such as " R" or " T", are
// accepted and ignored).
CandumpParseResult parse_candump_log(std::string_view line);

}  // namespace hip::hal
