// firmware/port/stm32f405/selftest/cycle_under_test.hpp: the control cycle the self-test runs on
// the emulated MCU (float) and on the host (double): the application's hip::control::Controller,
// driven through enable and the paper's motion (controller_cycle.hpp), the real control cycle.
#pragma once

#include "firmware/port/stm32f405/selftest/controller_cycle.hpp"

namespace hip::port::selftest {

template <typename S>
using CycleUnderTest = ControllerCycle<S>;

}  // namespace hip::port::selftest
