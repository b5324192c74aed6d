// firmware/port/stm32f405/estop_debounce.hpp: the hardware e-stop input's debounce, sampled once
// per main-loop pass (1 kHz). The input is a normally-closed switch to ground with the pin pulled
// up (board.hpp): pressed and broken wire both read high, so "high" is always the safe reading.
// The filter is asymmetric, in the safe direction:
//   - active after kAssertSamples consecutive high samples: one sample of noise on a long cable
//     does not stop the joint, a press does within kAssertSamples ms;
//   - released only after kReleaseSamples consecutive low samples: a contact that bounces open
//     and closed as the button is pulled out, or a wire that makes contact now and then, keeps the
//     e-stop active; only a loop that stays closed releases it.
// Releasing does not re-enable anything: the controller stays in fault (emergency_stop latched)
// until the user resets and enables, as after the host's e-stop command.
#pragma once

#include <cstdint>

namespace hip::port {

class EstopDebounce {
 public:
  static constexpr std::uint16_t kAssertSamples = 2;    // 2 ms at 1 kHz
  static constexpr std::uint16_t kReleaseSamples = 50;  // 50 ms of a closed loop

  // Starts released: an unwired or open input reads high through the pull-up, so it is active
  // kAssertSamples ms after power-up, before the drives are even configured.
  bool update(bool raw_active) noexcept {
    if (raw_active) {
      low_ = 0;
      if (high_ < kAssertSamples) ++high_;
      if (high_ >= kAssertSamples) active_ = true;
    } else {
      high_ = 0;
      if (low_ < kReleaseSamples) ++low_;
      if (low_ >= kReleaseSamples) active_ = false;
    }
    return active_;
  }
  bool active() const noexcept { return active_; }

 private:
  bool active_ = false;
  std::uint16_t high_ = 0, low_ = 0;
};

}  // namespace hip::port
