// hal/linux/fd_wait.cpp: ppoll with an absolute deadline (see the header).
#include "hal/linux/fd_wait.hpp"

#include <poll.h>

#include <cerrno>
#include <ctime>

#include "hal/linux/monotonic_clock.hpp"

namespace hip::hal {

WaitResult wait_readable(int fd, Nanos deadline) noexcept {
  for (;;) {
    const Nanos left = deadline - monotonic_clock().now();
    timespec ts{};
    if (left > 0) {
      ts.tv_sec = static_cast<time_t>(left / 1'000'000'000);
      ts.tv_nsec = static_cast<long>(left % 1'000'000'000);
    }
    pollfd p{fd, POLLIN, 0};
    const int n = ppoll(&p, 1, &ts, nullptr);
    if (n > 0)
      return (p.revents & (POLLIN | POLLERR | POLLHUP)) ? WaitResult::kReadable
                                                        : WaitResult::kError;
    if (n == 0) {
      if (deadline - monotonic_clock().now() > 0) continue;  // woke a hair early: wait the rest
      return WaitResult::kTimeout;
    }
    if (errno != EINTR) return WaitResult::kError;
  }
}

}  // namespace hip::hal
