// firmware/canopen/current_loop_gains.hpp: the EPOS4 current controller's PI gains (30A0:01 P in
// uV/A, 30A0:02 I in uV/(A ms)) designed from the motor's terminal resistance R and inductance L.
//
// The winding is the plant G(s) = 1 / (L s + R). A PI C(s) = Kp + Ki / s whose zero cancels the
// winding's pole (Ki / Kp = R / L) leaves the open loop Kp / (L s): a first-order closed loop
// with bandwidth wc = Kp / L. So, for a chosen bandwidth wc [rad/s]:
//   Kp = L wc   [V/A]          Ki = R wc   [V/(A s)]
// and in the drive's units Kp x 1e6 uV/A, Ki x 1e6 uV/V x 1e-3 s/ms = Ki x 1e3 uV/(A ms).
// The bandwidth is a tenth of the 25 kHz current loop rate (docs/epos4-facts.md section 5): the
// loop's sample-and-PWM delay of about 1.5 samples (60 us) then costs about 43 degrees of phase
// at wc, which leaves a phase margin near 47 degrees.
#pragma once

#include <cstdint>

namespace hip::canopen {

inline constexpr double kCurrentLoopBandwidthHz = 2000.0;

struct CurrentLoopGains {
  std::uint32_t p_uV_per_A = 0;     // 30A0:01
  std::uint32_t i_uV_per_A_ms = 0;  // 30A0:02
};

constexpr CurrentLoopGains current_loop_gains(
    double resistance_ohm, double inductance_h,
    double bandwidth_hz = kCurrentLoopBandwidthHz) noexcept {
  const double wc = 2.0 * 3.14159265358979323846 * bandwidth_hz;
  const double kp = inductance_h * wc * 1e6;    // uV/A
  const double ki = resistance_ohm * wc * 1e3;  // uV/(A ms)
  auto to_u32 = [](double v) {
    return v <= 0.0            ? std::uint32_t{0}
           : v >= 4294967295.0 ? std::uint32_t{0xFFFFFFFFu}
                               : static_cast<std::uint32_t>(v + 0.5);
  };
  return {to_u32(kp), to_u32(ki)};
}

}  // namespace hip::canopen
