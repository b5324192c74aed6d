// host_tools/hipctl/motor_sizing.hpp: motor sizing for a trajectory and payload, the paper's
// stated purpose ("a theoretical basis for ... motor selection"). For a candidate transmission
// it takes the exact inverse dynamics along the trajectory (firmware/model motor_torques, with
// gear efficiency, rotor and gear inertia, friction) and checks each motor:
//   peak torque   <= what the drive's current limit gives (k_t * I_limit) and the stall torque
//   RMS torque    <= the motor's nominal (max continuous) torque: the thermal check
//   headroom      peak torque <= nominal torque, so the cycle runs continuously and the
//                 current limit (2.5 x nominal on the RE 40 at 15 A) stays free for the feedback
//   speed         peak motor speed <= no-load speed
//   voltage       R i + k_e omega <= supply voltage (24 V) at every instant, i = tau / k_t
// and the smallest catalogue gear ratio (maxon GP 42 C, firmware/model/default_parameters.hpp)
// with which all three motors pass. Gearhead inertia is added to the rotor's.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "firmware/model/parameters.hpp"
#include "host_tools/hipctl/model_io.hpp"

namespace hip::tools {

struct MotorLoad {
  double peak_torque = 0;   // N m at the motor shaft
  double rms_torque = 0;    // N m
  double peak_speed = 0;    // rad/s at the motor shaft
  double peak_voltage = 0;  // V the drive must apply
  bool peak_ok = false, thermal_ok = false, headroom_ok = false, speed_ok = false,
       voltage_ok = false;
  bool pass() const { return peak_ok && thermal_ok && headroom_ok && speed_ok && voltage_ok; }
  std::string limiting() const;  // the first failed check's name, or "ok"
};

struct SizingCase {
  double ratio = 1, efficiency = 1, added_inertia = 0;
  std::string name;  // "direct drive", "GP 42 C 12:1"
  std::array<MotorLoad, 3> motors{};
  bool pass() const { return motors[0].pass() && motors[1].pass() && motors[2].pass(); }
};

// Rows t, q, qdot, qddot of a q-space trajectory (the caller samples it).
struct QSample {
  double t = 0;
  model::Vec3<double> q, qdot, qddot;
};

// "paper" (eq. 36) or a trajectory file (t,alpha,beta,gamma; trajectory_file.hpp, the firmware's
// spline) sampled every dt. Throws BadInput for a bad file.
std::vector<QSample> sample_trajectory(const std::string& which, double dt);

// One candidate: the parameters with every drive's transmission replaced.
SizingCase size_case(const model::Parameters<double>& p, const std::vector<QSample>& traj,
                     double ratio, double efficiency, double added_inertia, std::string name);

// Direct drive, then every catalogue option in increasing ratio.
std::vector<SizingCase> size_all(const model::Parameters<double>& p,
                                 const std::vector<QSample>& traj);

}  // namespace hip::tools
