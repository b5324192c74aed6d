// host_tools/hipctl/frame_decoder.hpp: one CAN frame as one line of meaning, for `hipctl dump`
// and `record`: NMT, SYNC, EMCY (EPOS4 codes by name), heartbeat (CiA 301 7.2.8), SDO (CiA 301
// 7.2.4: index, sub-index, values, abort names), PDOs by the mapping the controller's master
// configures (firmware/canopen/pdo_layout.hpp: RPDO1 target torque, RPDO2 controlword, TPDO1
// position actual, TPDO2 statusword with its CiA 402 state), and the host protocol by its table
// (firmware/app/host_protocol.hpp: message and signal names, physical values with units, enums
// by name).
#pragma once

#include <string>

#include "hal/can.hpp"

namespace hip::tools {

// E.g. "SDO 1 rx  upload request 0x6060:00", "StatusPose alpha=0.1000 rad beta=...".
std::string decode_frame(const hal::CanFrame& f);

}  // namespace hip::tools
