// firmware/app/real.hpp: the scalar of the application layer's control data (the controller core
// it instantiates, its inputs and outputs, host commands, telemetry): float on the MCU, whose
// Cortex-M4F FPU is single precision (double would run in software, ~10x the cycle), double on
// Linux, where the simulator and the host tools read the same node. The control core and the
// model are templates on the scalar; the application is compiled once per target, so the choice is
// a build setting (HIP_APP_REAL_FLOAT, set for the cross build in firmware/app/CMakeLists.txt)
// rather than a template parameter threaded through every consumer. Bus-side figures (bus load,
// host-protocol physical values, unit conversion at the CANopen edge) stay double: they are
// computed at start-up or a few times per cycle.
#pragma once

namespace hip::app {

#if defined(HIP_APP_REAL_FLOAT)
using Real = float;
#else
using Real = double;
#endif

}  // namespace hip::app
