// firmware/port/linux/rt_setup.hpp: what a Linux process can do to make its control thread
// real-time: lock its memory (mlockall: no page faults in the cycle) and run the thread under
// SCHED_FIFO. Both need privileges (CAP_IPC_LOCK / CAP_SYS_NICE or an rtprio limit); without
// them the port runs best effort after one warning naming what was refused.
#pragma once

#include <string>
#include <thread>

namespace hip::port {

struct RtResult {
  bool ok = true;
  std::string warning;  // empty when ok
};

RtResult lock_memory() noexcept;
RtResult make_realtime(std::thread& t, int priority) noexcept;

}  // namespace hip::port
