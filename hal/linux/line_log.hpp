// hal/linux/line_log.hpp: an output log (CSV, candump log) that streams to disk while it is
// written, so a process that is killed leaves its log complete up to its last flush. Lines are
// buffered in memory and handed to the kernel with write(2) only as whole lines, at least every
// `flush_interval` of the caller's clock and whenever the buffer fills: a SIGKILL can only come
// between two write calls, and what a write call handed over is in the page cache, so the file
// never ends inside a line. The file is opened (created, truncated) by open(), before any work is
// done, so a bad path is one line at the start, not a lost run at the end.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace hip::hal {

class LineLog {
 public:
  // The longest a line waits in memory (while lines keep coming, or flush_if_due is called): half
  // the 100 ms a log may lose at a kill, the other half is for a process that is scheduled late.
  static constexpr std::int64_t kFlushIntervalNs = 50'000'000;
  static constexpr std::size_t kBufferBytes = 256u << 10;  // a full buffer is flushed at once

  LineLog() = default;
  ~LineLog();
  LineLog(const LineLog&) = delete;
  LineLog& operator=(const LineLog&) = delete;

  // Creates or truncates `path`; the error names the path and `what` ("pose log"); empty on
  // success.
  std::string open(const std::string& path, const std::string& what);
  bool is_open() const noexcept { return fd_ >= 0; }

  // Appends one line (without its newline). Flushes when the buffer is full or when
  // kFlushIntervalNs has passed since the last flush on `now_ns` (any monotonic clock in ns).
  void line(std::string_view text, std::int64_t now_ns);
  // Appends a line being built in place: the caller formats into the returned string, then calls
  // end_line. Saves a copy per row in loops that format many numbers.
  std::string& begin_line() noexcept { return buffer_; }
  void end_line(std::int64_t now_ns);

  // Flushes when the buffer is full or kFlushIntervalNs has passed since the last flush: for a
  // loop that may go quiet (no lines for a while), called on its own clock.
  void flush_if_due(std::int64_t now_ns);
  // Hands every whole buffered line to the kernel (a line still being built stays). False after
  // any write error (kept: see error()).
  bool flush();
  // Flushes and closes; the error of the whole log's life, empty when every write succeeded.
  std::string close();
  const std::string& error() const noexcept { return error_; }
  std::uint64_t lines() const noexcept { return lines_; }

 private:
  int fd_ = -1;
  std::string path_, what_, buffer_, error_;
  std::int64_t last_flush_ns_ = INT64_MIN;
  std::uint64_t lines_ = 0;
};

}  // namespace hip::hal
