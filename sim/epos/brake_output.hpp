// sim/epos/brake_output.hpp: the EPOS4's holding-brake output (a digital output configured for
// the holding-brake function). The drive keeps the brake engaged (output off: a spring-applied
// brake holds without power) whenever it is not in Operation enabled, and releases it a delay
// after it enters Operation enabled. The EPOS4 configures the output and its timing through its
// digital-output objects, which our sources (docs/epos4-facts.md) do not document: the emulator
// takes the delay from its DriveConfig instead of an object, and exports no such object.
#pragma once

#include "hal/clock.hpp"

namespace hip::sim::epos {

class BrakeOutput {
 public:
  explicit BrakeOutput(hal::Nanos release_delay = 0) : release_delay_(release_delay) {}

  // Once per drive step with the power state machine's state.
  void update(bool operation_enabled, hal::Nanos now) noexcept {
    if (!operation_enabled) {
      enabled_since_ = -1;
      engaged_ = true;
      return;
    }
    if (enabled_since_ < 0) enabled_since_ = now;
    engaged_ = now - enabled_since_ < release_delay_;
  }
  bool engaged() const noexcept { return engaged_; }

 private:
  hal::Nanos release_delay_;
  hal::Nanos enabled_since_ = -1;
  bool engaged_ = true;
};

}  // namespace hip::sim::epos
