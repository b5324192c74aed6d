// sim/runner/load_tuned_gains.cpp: see load_tuned_gains.hpp.
#include "sim/runner/load_tuned_gains.hpp"

#include "firmware/model/dynamics.hpp"
#include "firmware/model/kinematics.hpp"

namespace hip::sim::runner {

std::array<double, 3> motor_side_inertias(const model::Parameters<double>& p,
                                          const Eigen::Vector3d& q0) {
  const auto ik = model::inverse_kinematics<double>(q0);
  const model::Mat3<double> m = model::mass_matrix_with_rotors<double>(p, ik.theta, q0);
  std::array<double, 3> j{};
  for (std::size_t i = 0; i < 3; ++i) {
    const double n = p.drive[i].gear_ratio;
    j[i] = m(static_cast<int>(i), static_cast<int>(i)) / (n * n);
  }
  return j;
}

std::array<epos::DriveConfig, 3> load_tuned_drive_configs(const model::Parameters<double>& p,
                                                          const Eigen::Vector3d& q0) {
  const std::array<double, 3> j = motor_side_inertias(p, q0);
  std::array<epos::DriveConfig, 3> c{};
  for (std::size_t i = 0; i < 3; ++i) {
    const double scale = j[i] / kStockGainsInertia;
    c[i].gains.velocity_kp *= scale;
    c[i].gains.velocity_ki *= scale;
  }
  return c;
}

}  // namespace hip::sim::runner
