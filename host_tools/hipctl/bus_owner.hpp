// host_tools/hipctl/bus_owner.hpp: whether a controller is running the drives on a bus, from what
// it sends on its own: SYNC (0x080, CiA 301 7.2.5: only a running master produces it) and the
// controller's heartbeat (0x700 + its node id, canopen::DriveConfigParams::controller_node). A
// tool that must not change a drive under a running controller (`config restore`) listens first
// and refuses before it sends anything.
#pragma once

#include <optional>
#include <string>

#include "hal/can.hpp"

namespace hip::tools {

// Listens for `seconds` (at least two of the controller's 10 ms heartbeat periods are needed);
// returns what shows a controller ("SYNC and the controller's heartbeat (node 127, operational)"),
// or nothing when neither was seen.
std::optional<std::string> running_controller(hal::CanBus& bus, double seconds);

}  // namespace hip::tools
