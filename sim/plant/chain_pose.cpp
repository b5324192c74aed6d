// sim/plant/chain_pose.cpp: initial conditions of the plant from the closed-form inverse
// kinematics (chain_pose.hpp). Uses firmware/model's kinematics only, never its dynamics.
#include "sim/plant/chain_pose.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "firmware/model/body_frames.hpp"
#include "firmware/model/kinematics.hpp"
#include "firmware/model/rotation.hpp"

namespace hip::sim {

MechanismAxes mechanism_axes() {
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  return MechanismAxes{model::motor_axes<double>(), model::intermediate_axes<double>(zero),
                       model::platform_axes<double>(zero), model::platform_axes_local<double>()};
}

ChainPose chain_pose(const Eigen::Vector3d& q, const Eigen::Vector3d& qdot) {
  if (!model::all_finite(q) || !model::all_finite(qdot))
    throw std::invalid_argument("plant: initial pose or rate is not finite");
  const model::IkResult<double> ik = model::inverse_kinematics(q);
  if (ik.status != model::KinStatus::kOk)
    throw std::invalid_argument("plant: initial pose q = (" + std::to_string(q(0)) + ", " +
                                std::to_string(q(1)) + ", " + std::to_string(q(2)) + ") is " +
                                std::string(model::kin_status_name(ik.status)) +
                                " for the inverse kinematics");
  const Eigen::Matrix3d n = model::motor_axes<double>();
  const Eigen::Matrix3d p = model::intermediate_axes(ik.theta);
  const Eigen::Matrix3d s = model::platform_axes(q);
  const Eigen::Vector3d omega = model::angular_velocity_matrix(q) * qdot;
  ChainPose c;
  c.theta = ik.theta;
  c.platform = model::rotation(q);
  for (int i = 0; i < 3; ++i) {
    const auto k = static_cast<std::size_t>(i);
    c.proximal[k] = model::proximal_frame<double>(i, p.col(i));
    c.distal[k] = model::distal_frame<double>(p.col(i), s.col(i));
    Eigen::Matrix3d axes;
    axes << n.col(i), p.col(i), s.col(i);
    const Eigen::FullPivLU<Eigen::Matrix3d> lu(axes);
    if (std::abs(axes.determinant()) < 1e-9)
      throw std::invalid_argument("plant: initial pose is singular: the axes of chain " +
                                  std::to_string(i + 1) + " are coplanar");
    c.rates[k] = lu.solve(omega);
  }
  return c;
}

Eigen::Vector3d euler_angles(const Eigen::Matrix3d& r) {
  return Eigen::Vector3d(std::atan2(r(1, 0), r(0, 0)), std::asin(std::clamp(-r(2, 0), -1.0, 1.0)),
                         std::atan2(r(2, 1), r(2, 2)));
}

}  // namespace hip::sim
