// firmware/canopen/real.hpp: the scalar of the CANopen master's conversions at the drive edge
// (units.hpp: counts -> rad, N*m -> per mille), which run in every cycle: float on the MCU, whose
// Cortex-M4F FPU is single precision (double would be a software routine per operation), double on
// Linux. A build setting (HIP_CANOPEN_REAL_FLOAT, set for the cross build in
// firmware/canopen/CMakeLists.txt), like app::Real (firmware/app/real.hpp) one layer up; the two
// are set together for the MCU, and a host build of a float node keeps a double master.
// Start-up figures (bus load, configuration values) stay double.
#pragma once

namespace hip::canopen {

#if defined(HIP_CANOPEN_REAL_FLOAT)
using Real = float;
#else
using Real = double;
#endif

}  // namespace hip::canopen
