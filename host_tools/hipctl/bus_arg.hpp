// host_tools/hipctl/bus_arg.hpp: the `--bus BUS` option and NODE argument every bus subcommand
// shares: opening the bus string (hal/open_bus.hpp) with a bad string as BadInput (exit 2), and a
// node id checked against CiA 301's 1..127.
#pragma once

#include <fmt/core.h>

#include <memory>
#include <string>

#include "firmware/canopen/cia301.hpp"
#include "hal/linux/udp_bus.hpp"
#include "hal/open_bus.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/parse.hpp"

namespace hip::tools {

inline constexpr const char* kBusHelp =
    "bus string: udp[:GROUP:PORT] (software bus), socketcan:IF, virtual:NAME";
inline constexpr const char* kDefaultBus = "udp";

// hipctl is not real time: on the software bus it takes a deep receive buffer, so that a while
// without the CPU loses no frame (udp_bus.hpp).
inline std::unique_ptr<hal::CanBus> open_bus_or_throw(const std::string& spec) {
  auto r = hal::open_bus(spec);
  if (!r) throw BadInput(r.error);
  if (auto* udp = dynamic_cast<hal::UdpBus*>(r.bus.get()))
    (void)udp->set_receive_buffer(hal::kUdpReceiveBuffer);
  return std::move(r.bus);
}

inline canopen::NodeId parse_node_id(const std::string& text) {
  const long v = parse_integer("NODE", text, 0);
  if (v < 1 || v > canopen::kMaxNodeId) {
    throw BadInput(fmt::format("NODE: {} is not a node id 1..127", text));
  }
  return static_cast<canopen::NodeId>(v);
}

}  // namespace hip::tools
