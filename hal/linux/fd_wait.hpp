// hal/linux/fd_wait.hpp: waiting for a socket to become readable until an absolute
// CLOCK_MONOTONIC deadline with ppoll, which takes a nanosecond timespec (SO_RCVTIMEO and
// poll's millisecond timeout round up to jiffies / ms). Retries after signals with the
// remaining time, so a deadline is neither missed nor stretched.
#pragma once

#include "hal/can.hpp"

namespace hip::hal {

enum class WaitResult { kReadable, kTimeout, kError };

// A deadline in the past polls once without sleeping.
WaitResult wait_readable(int fd, Nanos deadline) noexcept;

}  // namespace hip::hal
