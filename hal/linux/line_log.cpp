// hal/linux/line_log.cpp: see line_log.hpp.
#include "hal/linux/line_log.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "hal/linux/text_file.hpp"

namespace hip::hal {

LineLog::~LineLog() { (void)close(); }

std::string LineLog::open(const std::string& path, const std::string& what) {
  (void)close();
  path_ = path;
  what_ = what;
  error_.clear();
  lines_ = 0;
  if (std::string why = check_output_path(path, what); !why.empty()) return error_ = why;
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0)
    return error_ = path + ": cannot write the " + what + " (" + std::strerror(errno) + ")";
  buffer_.clear();
  buffer_.reserve(kBufferBytes + 4096);
  last_flush_ns_ = INT64_MIN;
  return {};
}

void LineLog::line(std::string_view text, std::int64_t now_ns) {
  buffer_.append(text);
  end_line(now_ns);
}

void LineLog::end_line(std::int64_t now_ns) {
  buffer_.push_back('\n');
  ++lines_;
  flush_if_due(now_ns);
}

void LineLog::flush_if_due(std::int64_t now_ns) {
  if (last_flush_ns_ == INT64_MIN) last_flush_ns_ = now_ns;  // the first line starts the interval
  if (buffer_.size() >= kBufferBytes || now_ns - last_flush_ns_ >= kFlushIntervalNs) {
    (void)flush();
    last_flush_ns_ = now_ns;
  }
}

bool LineLog::flush() {
  if (fd_ < 0) {
    buffer_.clear();
    return error_.empty();
  }
  // Only whole lines: a line being built in place (begin_line) stays in the buffer.
  const std::size_t last = buffer_.rfind('\n');
  const std::size_t whole = last == std::string::npos ? 0 : last + 1;
  std::size_t done = 0;
  while (done < whole) {
    const ssize_t n = ::write(fd_, buffer_.data() + done, whole - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      if (error_.empty())
        error_ = path_ + ": writing the " + what_ + " failed (" + std::strerror(errno) + ")";
      break;
    }
    done += static_cast<std::size_t>(n);
  }
  buffer_.erase(0, whole);
  return error_.empty();
}

std::string LineLog::close() {
  if (fd_ < 0) return error_;
  (void)flush();
  if (::close(fd_) != 0 && error_.empty()) error_ = path_ + ": closing the " + what_ + " failed";
  fd_ = -1;
  return error_;
}

}  // namespace hip::hal
