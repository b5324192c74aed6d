// sim/epos/drive_wiring.hpp: how the motor and encoder around an emulated EPOS4 are wired and
// what they are, as opposed to what the drive is configured to believe (its object dictionary).
// The defaults are a correctly wired rig. The other values are the mistakes commissioning
// (`hipctl commission`) must find before the first enable:
//   motor_reversed     motor leads swapped: the drive's current turns the shaft backwards (the
//                      drive still measures the current it drives, with its own sign);
//   encoder_reversed   encoder channels A and B swapped: counts and speed run backwards;
//   encoder_counts_per_turn  the encoder fitted has this many quadrature counts per turn while
//                      3010:01 says another (0: what 3010:01 says);
//   rated_torque_factor  the drive delivers this multiple of the current the per mille of 6076
//                      asks for, i.e. its rated torque is not the 6076 the master wrote and reads
//                      back (a drive whose torque unit or motor data differ from the master's);
//   motor_type         the motor fitted (6402 codes; 0: whatever 6402 says). A brushed motor
//                      behind a drive configured for a brushless one (or for Hall sensors it does
//                      not have) cannot be commutated: enabling raises the parameter error.
#pragma once

#include <cstdint>

namespace hip::sim::epos {

struct DriveWiring {
  bool motor_reversed = false;
  bool encoder_reversed = false;
  std::int32_t encoder_counts_per_turn = 0;
  double rated_torque_factor = 1.0;
  std::uint16_t motor_type = 0;
};

}  // namespace hip::sim::epos
