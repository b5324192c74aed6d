// hal/linux/text_file.cpp: see text_file.hpp.
#include "hal/linux/text_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string_view>

namespace hip::hal {
namespace {

std::string kind_of(mode_t m) {
  if (S_ISDIR(m)) return "a directory";
  if (S_ISCHR(m)) return "a character device";
  if (S_ISBLK(m)) return "a block device";
  if (S_ISFIFO(m)) return "a pipe";
  if (S_ISSOCK(m)) return "a socket";
  return "not a regular file";
}

std::string parent_of(const std::string& path) {
  const auto slash = path.rfind('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

}  // namespace

TextFileResult read_text_file(const std::string& path, const std::string& what,
                              std::size_t max_bytes) {
  TextFileResult r;
  auto fail = [&](const std::string& why) {
    r.text.clear();
    r.error = path + ": " + why;
    return r;
  };
  if (path.empty()) return fail("empty " + what + " name");
  // Opened without blocking, so a FIFO with no writer cannot hang us before the check below.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) return fail("cannot open " + what + " (" + std::strerror(errno) + ")");
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    ::close(fd);
    return fail("cannot read " + what + " (" + std::strerror(errno) + ")");
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    return fail("is " + kind_of(st.st_mode) + ", not a " + what);
  }
  if (static_cast<std::size_t>(st.st_size) > max_bytes) {
    ::close(fd);
    return fail(what + " of " + std::to_string(st.st_size) + " bytes is larger than the " +
                std::to_string(max_bytes) + " bytes accepted");
  }
  r.text.resize(static_cast<std::size_t>(st.st_size));
  std::size_t got = 0;
  while (got < r.text.size()) {
    const ssize_t n = ::read(fd, r.text.data() + got, r.text.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // a file that shrank while read: take what is there
    got += static_cast<std::size_t>(n);
  }
  ::close(fd);
  r.text.resize(got);
  if (const auto nul = std::string_view(r.text).find('\0'); nul != std::string_view::npos) {
    return fail("byte " + std::to_string(nul + 1) + " is NUL: not a text " + what);
  }
  return r;
}

std::string check_output_path(const std::string& path, const std::string& what) {
  if (path.empty()) return "empty " + what + " name";
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) return path + ": is a directory, not a " + what;
    if (::access(path.c_str(), W_OK) != 0) return path + ": " + what + " is not writable";
    return {};
  }
  const std::string parent = parent_of(path);
  if (::stat(parent.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) {
    return path + ": cannot write the " + what + ": folder '" + parent + "' does not exist";
  }
  if (::access(parent.c_str(), W_OK) != 0)
    return path + ": cannot write the " + what + " in '" + parent + "'";
  return {};
}

}  // namespace hip::hal
