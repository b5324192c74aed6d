// sim/plant/simtk_geometry.hpp: the small geometry the Simbody model of the mechanism is built
// from: Eigen <-> SimTK conversions, body mass properties about the body origin (with a motor
// rotor reflected into a proximal link), and pin frames whose angle is 0 at the home pose.
// Internal to sim/plant; only files compiled as C++17 include it (Simbody's headers,
// sim/plant/CMakeLists.txt).
#pragma once

#include <Simbody.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

#include "firmware/model/parameters.hpp"

namespace hip::sim::geometry {

using Eigen::Matrix3d;
using Eigen::Vector3d;

inline SimTK::Vec3 to_simtk(const Vector3d& v) { return SimTK::Vec3(v(0), v(1), v(2)); }

inline SimTK::Mat33 to_simtk(const Matrix3d& m) {
  SimTK::Mat33 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = m(i, j);
  return r;
}

inline Matrix3d to_eigen(const SimTK::Mat33& m) {
  Matrix3d r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = m(i, j);
  return r;
}

// Mass properties about the body origin O from Parameters' (mass, com, inertia about the com),
// plus an optional axisymmetric rotor (axial inertia `rotor`, about body axis `rotor_axis`).
inline SimTK::MassProperties mass_properties(const model::RigidBody<double>& b, double rotor = 0.0,
                                             const Vector3d& rotor_axis = Vector3d::UnitX()) {
  const Vector3d c = b.com;
  Matrix3d i_o = b.inertia + b.mass * (c.squaredNorm() * Matrix3d::Identity() - c * c.transpose());
  // A thin disc: axial J, transverse J/2 (a physically valid tensor; only the axial part enters
  // the motion of a body that turns about that axis alone).
  i_o += rotor * (rotor_axis * rotor_axis.transpose() +
                  0.5 * (Matrix3d::Identity() - rotor_axis * rotor_axis.transpose()));
  // Simbody accepts zero mass only with a zero centre of mass offset.
  const SimTK::Vec3 com = b.mass > 0.0 ? to_simtk(c) : SimTK::Vec3(0);
  return SimTK::MassProperties(b.mass, com, SimTK::Inertia(to_simtk(i_o)));
}

// Pin frames for a body whose home orientation in ground is r_gb0 on a parent at r_gp0, turning
// about `axis_b` (in the body frame). The pin angle is 0 at the home pose.
struct PinFrames {
  Matrix3d r_pf;  // F in the parent
  Matrix3d r_bm;  // M in the body
};

inline PinFrames pin_frames(const Matrix3d& r_gp0, const Matrix3d& r_gb0, const Vector3d& axis_b) {
  PinFrames f;
  f.r_bm = to_eigen(SimTK::Rotation(SimTK::UnitVec3(to_simtk(axis_b)), SimTK::ZAxis).asMat33());
  f.r_pf = r_gp0.transpose() * r_gb0 * f.r_bm;
  return f;
}

// The pin angle that puts the body at r_gb on a parent at r_gp: R_FM = Rz(angle).
inline double pin_angle(const PinFrames& f, const Matrix3d& r_gp, const Matrix3d& r_gb) {
  const Matrix3d r_fm = f.r_pf.transpose() * r_gp.transpose() * r_gb * f.r_bm;
  return std::atan2(r_fm(1, 0), r_fm(0, 0));
}

inline SimTK::Transform pin_transform(const Matrix3d& r) {
  return SimTK::Transform(SimTK::Rotation(to_simtk(r), true), SimTK::Vec3(0));
}

}  // namespace hip::sim::geometry
