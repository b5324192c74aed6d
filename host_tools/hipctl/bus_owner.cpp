// host_tools/hipctl/bus_owner.cpp: see bus_owner.hpp.
#include "host_tools/hipctl/bus_owner.hpp"

#include <fmt/core.h>

#include "firmware/canopen/cia301.hpp"
#include "firmware/canopen/drive_config.hpp"
#include "hal/linux/monotonic_clock.hpp"

namespace hip::tools {

std::optional<std::string> running_controller(hal::CanBus& bus, double seconds) {
  const canopen::NodeId controller = canopen::DriveConfigParams{}.controller_node;
  const hal::Clock& clock = hal::monotonic_clock();
  const hal::Nanos end = clock.now() + static_cast<hal::Nanos>(seconds * 1e9);
  bool sync = false, heartbeat = false;
  unsigned state = 0;
  while (clock.now() < end) {
    hal::CanFrame f;
    const hal::RecvResult r = bus.receive(f, end);
    if (r.status != hal::RecvStatus::kFrame) continue;
    if (f.extended || f.rtr) continue;
    if (f.id == canopen::cob::kSync) sync = true;
    if (f.id == canopen::cob::kHeartbeat + controller && f.len >= 1) {
      heartbeat = true;
      state = f.data[0] & 0x7F;
    }
  }
  if (!sync && !heartbeat) return std::nullopt;
  const char* st = state == 0x05   ? "operational"
                   : state == 0x7F ? "pre-operational"
                   : state == 0x04 ? "stopped"
                                   : "boot-up";
  if (sync && heartbeat)
    return fmt::format("SYNC and the controller's heartbeat (node {}, {})", controller, st);
  if (sync) return std::string("SYNC (a CANopen master is running)");
  return fmt::format("the controller's heartbeat (node {}, {})", controller, st);
}

}  // namespace hip::tools
