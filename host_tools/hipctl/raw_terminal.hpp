// host_tools/hipctl/raw_terminal.hpp: the terminal for `hipctl jog`'s interactive UI. Puts the
// terminal into non-canonical, no-echo mode (termios), hides the cursor and switches to the
// alternate screen (ANSI/xterm escapes), and restores all of it on every way out: the destructor
// (normal exit, an exception unwinding), and SIGINT / SIGTERM / SIGHUP, whose handlers only set a
// flag (the UI loop polls it and returns, so the destructor runs). By hand because it is ~100
// lines: curses would add a library for a screen of text.
#pragma once

#include <termios.h>

#include <chrono>
#include <csignal>
#include <optional>
#include <string>

namespace hip::tools {

class RawTerminal {
 public:
  // Throws Failure when stdin/stdout is not a terminal or termios fails.
  RawTerminal();
  ~RawTerminal();
  RawTerminal(const RawTerminal&) = delete;
  RawTerminal& operator=(const RawTerminal&) = delete;

  // The next byte typed within `wait`, if any.
  std::optional<char> read_key(std::chrono::microseconds wait);
  // Replaces the screen's contents (cursor home, each line cleared to its end).
  void draw(const std::string& screen);
  // A SIGINT / SIGTERM / SIGHUP arrived: the caller should return.
  static bool interrupted();
  static int signal_number();
  void restore();  // idempotent; also what the destructor does

 private:
  termios saved_{};
  bool active_ = false;
  struct sigaction old_int_ {
  }, old_term_{}, old_hup_{};
};

}  // namespace hip::tools
