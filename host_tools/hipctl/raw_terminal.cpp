// host_tools/hipctl/raw_terminal.cpp: see raw_terminal.hpp.
#include "host_tools/hipctl/raw_terminal.hpp"

#include <fmt/core.h>
#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "host_tools/hipctl/cli_error.hpp"

namespace hip::tools {
namespace {

volatile std::sig_atomic_t g_signal = 0;

extern "C" void hip_raw_terminal_on_signal(int sig) { g_signal = sig; }

void write_all(const std::string& s) {
  const char* p = s.data();
  std::size_t left = s.size();
  while (left > 0) {
    const ssize_t n = ::write(STDOUT_FILENO, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    p += n;
    left -= static_cast<std::size_t>(n);
  }
}

}  // namespace

RawTerminal::RawTerminal() {
  if (!::isatty(STDIN_FILENO) || !::isatty(STDOUT_FILENO))
    throw Failure("jog: the interactive UI needs a terminal");
  if (::tcgetattr(STDIN_FILENO, &saved_) != 0)
    throw Failure(fmt::format("jog: tcgetattr: {}", std::strerror(errno)));
  g_signal = 0;
  struct sigaction sa {};
  sa.sa_handler = hip_raw_terminal_on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: a blocking poll returns at once
  ::sigaction(SIGINT, &sa, &old_int_);
  ::sigaction(SIGTERM, &sa, &old_term_);
  ::sigaction(SIGHUP, &sa, &old_hup_);
  termios raw = saved_;
  raw.c_lflag &= static_cast<tcflag_t>(~(ICANON | ECHO));  // ISIG stays: Ctrl-C is SIGINT
  raw.c_cc[VMIN] = 0;
  raw.c_cc[VTIME] = 0;
  if (::tcsetattr(STDIN_FILENO, TCSANOW, &raw) != 0) {
    const int e = errno;
    restore();
    throw Failure(fmt::format("jog: tcsetattr: {}", std::strerror(e)));
  }
  active_ = true;
  write_all("\x1b[?1049h\x1b[?25l\x1b[2J");  // alternate screen, hide cursor, clear
}

RawTerminal::~RawTerminal() { restore(); }

void RawTerminal::restore() {
  if (active_) {
    write_all("\x1b[?25h\x1b[?1049l");  // show cursor, back to the normal screen
    ::tcsetattr(STDIN_FILENO, TCSANOW, &saved_);
    active_ = false;
  }
  ::sigaction(SIGINT, &old_int_, nullptr);
  ::sigaction(SIGTERM, &old_term_, nullptr);
  ::sigaction(SIGHUP, &old_hup_, nullptr);
}

std::optional<char> RawTerminal::read_key(std::chrono::microseconds wait) {
  pollfd p{STDIN_FILENO, POLLIN, 0};
  const int ms = static_cast<int>(std::max<long long>(0, wait.count() / 1000));
  if (::poll(&p, 1, ms) <= 0) return std::nullopt;
  char c = 0;
  if (::read(STDIN_FILENO, &c, 1) != 1) return std::nullopt;
  return c;
}

void RawTerminal::draw(const std::string& screen) {
  std::string out = "\x1b[H";
  std::size_t start = 0;
  while (start <= screen.size()) {
    const std::size_t end = screen.find('\n', start);
    out += screen.substr(start, end == std::string::npos ? std::string::npos : end - start);
    out += "\x1b[K\r\n";
    if (end == std::string::npos) break;
    start = end + 1;
  }
  out += "\x1b[J";
  write_all(out);
}

bool RawTerminal::interrupted() { return g_signal != 0; }
int RawTerminal::signal_number() { return g_signal; }

}  // namespace hip::tools
