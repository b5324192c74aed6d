// sim/epos/motor_seam.hpp: the seam between an emulated EPOS4 drive and whatever turns its motor
// (sim/plant's motor + multibody model, or sim/epos/simple_motor.hpp when no plant is attached).
//
// Direction of data, once per drive step (see Epos4Drive::step in epos4_drive.hpp):
//
//     feedback = motor.feedback();                       // motor -> drive (sensors)
//     command  = drive.step(now, dt, feedback);          // drive runs its loops
//     motor.advance(command, dt);                        // drive -> motor (actuation)
//
// The drive side ends at the current loop: the drive asks for a motor current (after its output
// current limit 3001:02 and only while the power stage is on); the motor model decides what it can
// actually carry given the supply voltage, the winding R and L and the back-EMF, and reports that
// current back. The drive reads the motor shaft only through the encoder (counts) and the
// velocity estimate, as the real drive does. Units are SI and motor-side (before any gearhead).
#pragma once

#include <cstdint>

namespace hip::sim {

// Drive -> motor.
struct MotorCommand {
  // A. The current the drive's current loop asks the winding to carry (signed, positive = positive
  // motor torque = positive encoder direction). Already clamped to the output current limit
  // 3001:02. 0 when the power stage is off.
  double current_demand_A = 0.0;
  // false: the power stage's bridges are open (the motor coasts, no current can flow). true: the
  // current loop is active and current_demand_A applies.
  bool power_stage_enabled = false;
};

// Motor -> drive.
struct MotorFeedback {
  // A. The current actually flowing in the winding (signed like current_demand_A). The drive uses
  // it for 6077 torque actual and for its overcurrent supervision.
  double current_A = 0.0;
  // rad/s, motor shaft speed. Stands in for the drive's encoder-based velocity observer (the real
  // EPOS4 filters encoder edges); the drive uses it for the velocity loop and 606C.
  double velocity_rad_s = 0.0;
  // Quadrature counts of the motor encoder, free-running, wrapping modulo 2^32 like the real
  // counter. Resolution: 4 x 3010:01 counts per motor turn (Epos4Drive::encoder_counts_per_turn()).
  // The drive latches this at each SYNC into 6064 position actual.
  std::int32_t encoder_counts = 0;
  // false: the encoder signals are lost (cable, broken channel): the drive raises its encoder
  // error and the fault reaction.
  bool encoder_ok = true;
  // The encoder's index channel (once per encoder turn): how many index pulses the encoder
  // interface has seen so far, and the counter (encoder_counts' scale) it latched at the last one.
  // The interface latches at the pulse itself, so the count does not depend on the step rate.
  std::uint32_t index_pulses = 0;
  std::int32_t index_counts = 0;
  // V, the power supply at the drive's input (the EPOS4 50/5 runs on 10..50 V). The drive raises
  // undervoltage / overvoltage faults from it.
  double supply_voltage_V = 24.0;
};

}  // namespace hip::sim
