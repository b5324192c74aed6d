// firmware/port/linux/rt_setup.cpp: mlockall and SCHED_FIFO (see rt_setup.hpp).
#include "firmware/port/linux/rt_setup.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cstring>

namespace hip::port {

RtResult lock_memory() noexcept {
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) return {};
  return {false, std::string("mlockall: ") + std::strerror(errno)};
}

RtResult make_realtime(std::thread& t, int priority) noexcept {
  sched_param sp{};
  sp.sched_priority = priority;
  const int rc = pthread_setschedparam(t.native_handle(), SCHED_FIFO, &sp);
  if (rc == 0) return {};
  return {false, std::string("SCHED_FIFO priority ") + std::to_string(priority) + ": " +
                     std::strerror(rc)};
}

}  // namespace hip::port
