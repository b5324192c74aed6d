// sim/runner/load_tuned_gains.hpp: the emulated drives' velocity-loop gains tuned on the load they
// drive, as a real EPOS4 is (auto-tuning on the machine stores them in the drive, 30A2). The
// emulator's stock gains (sim/epos/motion_cascade.hpp CascadeGains) are tuned for the RE 40 rotor
// with a load of the same inertia: on the direct-drive rig the mechanism's inertia on each motor
// is far larger, the same gains give a loop many times slower, and the drives' own hold after a
// quick stop (605A = 6, the master lost) swings out and settles slowly. Here each axis keeps the
// stock's bandwidth and PI zero: its P and I gains are scaled by the axis's inertia on the motor
// side (the diagonal of model::mass_matrix_with_rotors at the pose q0 over n^2: rotor, gearhead
// and the mechanism) against the inertia the stock gains were tuned for. The velocity loop runs
// only in the drives' stops, holds and profile modes: in CST (the controller's mode) it is idle.
#pragma once

#include <Eigen/Core>
#include <array>

#include "firmware/model/parameters.hpp"
#include "sim/epos/epos4_drive.hpp"

namespace hip::sim::runner {

// The inertia (kg m^2, motor side) the stock CascadeGains were tuned for: the RE 40 rotor
// (142 g cm^2) plus a load of the same inertia.
inline constexpr double kStockGainsInertia = 2.0 * 142e-7;

// Each axis's inertia on the motor side at the pose q0 (kg m^2): the diagonal of
// model::mass_matrix_with_rotors over n^2.
std::array<double, 3> motor_side_inertias(const model::Parameters<double>& p,
                                          const Eigen::Vector3d& q0);

std::array<epos::DriveConfig, 3> load_tuned_drive_configs(const model::Parameters<double>& p,
                                                          const Eigen::Vector3d& q0);

}  // namespace hip::sim::runner
