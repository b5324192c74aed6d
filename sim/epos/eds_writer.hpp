// sim/epos/eds_writer.hpp: the emulator's object dictionary as an Electronic Data Sheet (CiA 306
// v1.3, INI format), generated from the same table the drive answers SDOs from, so CANopen tools
// (python-canopen, CANopen Magic, CANopenEditor) see exactly what the emulator implements.
#pragma once

#include <string>

namespace hip::sim::epos {

// The EDS text. Node-dependent defaults are written as "$NODEID+0x..." (CiA 306 4.6.3).
std::string write_eds();

}  // namespace hip::sim::epos
