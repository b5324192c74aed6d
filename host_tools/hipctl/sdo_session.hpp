// host_tools/hipctl/sdo_session.hpp: blocking SDO reads and writes from the host, for `sdo` and
// `config`. Drives the firmware's non-blocking SdoClient (firmware/canopen/sdo_client.hpp, CiA
// 301 7.2.4) with a host loop on the bus's receive deadline, so hipctl and the controller speak
// SDO with the same code. Errors come back as values (abort codes named by sdo_abort_name); the
// commands turn them into one line and exit 1.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "firmware/canopen/sdo_client.hpp"
#include "hal/can.hpp"

namespace hip::tools {

struct SdoOutcome {
  bool ok = false;
  std::vector<std::uint8_t> data;  // uploaded bytes (reads)
  std::string error;               // e.g. "object 0x6060:00: sub-index does not exist"
};

class SdoSession {
 public:
  // `timeout_s` per request/response (the SdoClient's timer).
  SdoSession(hal::CanBus& bus, canopen::NodeId node, double timeout_s = 0.5);

  SdoOutcome read(canopen::ObjectAddress obj);
  SdoOutcome write(canopen::ObjectAddress obj, const std::vector<std::uint8_t>& data);
  canopen::NodeId node() const noexcept { return node_; }

 private:
  SdoOutcome wait(canopen::ObjectAddress obj);

  hal::CanBus& bus_;
  canopen::NodeId node_;
  double timeout_s_;
  canopen::SdoClient client_;
};

// "6060", "0x6060", "6060:00", "0x1A00:1" -> address (index hex, sub hex or decimal with 0x).
// Throws BadInput naming the text.
canopen::ObjectAddress parse_object_address(const std::string& text);
std::string format_object_address(canopen::ObjectAddress a);

}  // namespace hip::tools
