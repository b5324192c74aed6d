// hal/open_bus.hpp: choose a bus by one string, the same in every executable:
//   socketcan:IF          a SocketCAN interface (can0, vcan0)
//   udp:GROUP:PORT        the software bus (UDP multicast on loopback, python-can compatible);
//                         plain "udp" means udp:239.74.163.2:43113
//   virtual:NAME          the in-process bus NAME (real-time mode: steady clock, thread-safe)
// A malformed string or a missing interface gives a result with one line naming the problem
// (no exception: the firmware's Linux port uses this too). Implemented per platform
// (hal/linux/open_bus.cpp on Linux).
#pragma once

#include <string_view>

#include "hal/open_result.hpp"

namespace hip::hal {

OpenBusResult open_bus(std::string_view spec);

// The channel name candump logs use for a bus string: the interface for socketcan:IF, NAME for
// virtual:NAME, "udp" for the software bus (python-can's logger writes the channel it opened).
std::string_view log_channel_name(std::string_view spec) noexcept;

}  // namespace hip::hal
