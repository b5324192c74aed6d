// firmware/port/linux/file_param_storage.cpp: see file_param_storage.hpp.
#include "firmware/port/linux/file_param_storage.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <vector>

namespace hip::port {
namespace {

bool write_all(int fd, const std::uint8_t* p, std::size_t n, off_t at) noexcept {
  while (n > 0) {
    const ssize_t w = ::pwrite(fd, p, n, at);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w;
    n -= static_cast<std::size_t>(w);
    at += w;
  }
  return true;
}

bool read_all(int fd, std::uint8_t* p, std::size_t n, off_t at) noexcept {
  while (n > 0) {
    const ssize_t r = ::pread(fd, p, n, at);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    p += r;
    n -= static_cast<std::size_t>(r);
    at += r;
  }
  return true;
}

}  // namespace

FileParamStorage::FileParamStorage(const std::string& path) {
  const std::size_t total = kSlots * kFileSlotBytes;
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) {
    error_ = "--param-store " + path + ": cannot open: " + std::strerror(errno);
    return;
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    error_ = "--param-store " + path + ": not a regular file";
    ::close(fd);
    return;
  }
  if (st.st_size == 0) {
    const std::vector<std::uint8_t> erased(total, 0xFF);
    if (!write_all(fd, erased.data(), erased.size(), 0) || ::fsync(fd) != 0) {
      error_ = "--param-store " + path + ": cannot initialise: " + std::strerror(errno);
      ::close(fd);
      return;
    }
  } else if (static_cast<std::size_t>(st.st_size) != total) {
    error_ = "--param-store " + path + ": " + std::to_string(st.st_size) +
             " bytes, a parameter store has " + std::to_string(total);
    ::close(fd);
    return;
  }
  fd_ = fd;
}

FileParamStorage::~FileParamStorage() {
  if (fd_ >= 0) ::close(fd_);
}

bool FileParamStorage::read(std::size_t slot, std::size_t offset,
                            std::span<std::uint8_t> out) noexcept {
  if (!in_slot(slot, offset, out.size())) return false;
  return read_all(fd_, out.data(), out.size(), static_cast<off_t>(slot * kFileSlotBytes + offset));
}

bool FileParamStorage::erase(std::size_t slot) noexcept {
  if (!in_slot(slot, 0, kFileSlotBytes)) return false;
  std::uint8_t erased[kFileSlotBytes];
  std::memset(erased, 0xFF, sizeof erased);
  return write_all(fd_, erased, sizeof erased, static_cast<off_t>(slot * kFileSlotBytes)) &&
         ::fsync(fd_) == 0;
}

bool FileParamStorage::program(std::size_t slot, std::size_t offset,
                               std::span<const std::uint8_t> data) noexcept {
  if (!in_slot(slot, offset, data.size()) || data.size() > kFileSlotBytes) return false;
  std::uint8_t now[kFileSlotBytes];
  const off_t at = static_cast<off_t>(slot * kFileSlotBytes + offset);
  if (!read_all(fd_, now, data.size(), at)) return false;
  for (std::size_t i = 0; i < data.size(); ++i) now[i] &= data[i];  // flash clears bits only
  return write_all(fd_, now, data.size(), at);
}

bool FileParamStorage::flush() noexcept { return fd_ >= 0 && ::fsync(fd_) == 0; }

}  // namespace hip::port
