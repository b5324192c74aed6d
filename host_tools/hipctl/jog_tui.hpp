// host_tools/hipctl/jog_tui.hpp: `hipctl jog` without --motor/--axis on a terminal: the
// interactive jog UI (jog_tui.cpp explains the keys and the keepalive).
#pragma once

#include <string>

namespace hip::tools {

struct JogTuiOptions {
  std::string bus;
  double timeout = 0.5;       // s for each reply
  double speed = 0.1;         // rad/s at start (rounded to the nearest speed step)
  double first_hold = 0.5;    // s a single key press counts as held (covers the key-repeat delay)
  double repeat_hold = 0.12;  // s after each repeated key byte
};

// Runs until the quit key, Ctrl-C, SIGTERM or SIGHUP; the terminal is restored on every path.
void run_jog_tui(const JogTuiOptions& o);

}  // namespace hip::tools
