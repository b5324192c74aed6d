// host_tools/hipctl/drive_parameter_set.hpp: which drive objects `config dump` saves and
// `config restore` writes: every parameter the controller's start-up configuration relies on
// (firmware/canopen/drive_config.hpp) plus the EPOS4 option codes and limits that shape its
// reactions (CiA 402 605A-605E, 6065, 6080, 6084, 6085), the profile modes' parameters (607F,
// 6081, 6083, 6086, the windows 6067/6068 and 606D/606E) and the motor/encoder data, and all
// four RPDOs and TPDOs (communication and mapping, CiA 301 7.5.2.35-38). As data, so dump,
// restore order and the verification read the same list.
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

#include "firmware/canopen/epos4_objects.hpp"
#include "host_tools/hipctl/sdo_value.hpp"

namespace hip::tools {

enum class ParamGroup : std::uint8_t {
  kPlain,       // written in list order
  kPdoComm,     // 1400-1403 / 1800-1803
  kPdoMapping,  // 1600-1603 / 1A00-1A03 (Pre-operational, count 0 before entries)
  kDerived,     // written after the plain ones (6076 follows 3001:01 and 3001:05 on an EPOS4)
};

struct DriveParameter {
  canopen::ObjectAddress object;
  SdoType type;
  std::string_view name;
  ParamGroup group;
};

// The full list, in dump order.
const std::vector<DriveParameter>& drive_parameter_set();

}  // namespace hip::tools
