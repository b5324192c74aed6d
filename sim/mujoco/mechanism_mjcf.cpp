// sim/mujoco/mechanism_mjcf.cpp: the MJCF generator (see mechanism_mjcf.hpp for the structure).
// The home axes below are paper eq. 1 and 5 evaluated at theta = 0, q = 0, written out rather
// than taken from firmware/model's kinematics so that the MuJoCo model is an independent statement
// of the geometry (tests/mujoco compares the two at random poses); the body frames built on them
// are firmware/model/body_frames.hpp's, the one definition the parameters are given in.
#include "sim/mujoco/mechanism_mjcf.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "firmware/model/body_frames.hpp"

namespace hip::sim {
namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

// Home axes: the motor axes theta_i turns about (eq. 1: P_3 = (-sin theta_3, -cos theta_3, 0)
// turns about -e_z), P_i(0) (eq. 1), S_i(0) = s_i (eq. 5).
const std::array<Vec3, 3> kMotor{Vec3::UnitX(), Vec3::UnitY(), -Vec3::UnitZ()};
const std::array<Vec3, 3> kP0{Vec3::UnitZ(), Vec3::UnitX(), -Vec3::UnitY()};
const std::array<Vec3, 3> kS0{Vec3::UnitY(), Vec3::UnitZ(), -Vec3::UnitX()};

Mat3 proximal_home(int i) { return model::proximal_frame<double>(i, kP0[i]); }
Mat3 distal_home(int i) { return model::distal_frame<double>(kP0[i], kS0[i]); }

std::string num(double v) { return fmt::format("{:.17g}", v); }
std::string vec(const Vec3& v) { return fmt::format("{} {} {}", num(v(0)), num(v(1)), num(v(2))); }

// MJCF xyaxes of a body whose frame, seen from its parent, has the columns of `rel`.
std::string xyaxes(const Mat3& rel) {
  return fmt::format("xyaxes=\"{} {}\"", vec(rel.col(0)), vec(rel.col(1)));
}

bool finite(const model::RigidBody<double>& b) {
  return std::isfinite(b.mass) && b.com.allFinite() && b.inertia.allFinite();
}

void check_body(const model::RigidBody<double>& b, const std::string& name) {
  if (!finite(b)) throw std::invalid_argument(name + ": non-finite mass property");
  if (b.mass < 0.0) throw std::invalid_argument(name + ": negative mass " + num(b.mass));
  if ((b.inertia - b.inertia.transpose()).cwiseAbs().maxCoeff() >
      1e-12 * (1.0 + b.inertia.cwiseAbs().maxCoeff())) {
    throw std::invalid_argument(name + ": inertia tensor is not symmetric");
  }
}

// <inertial>: COM in the body frame, inertia tensor about the COM in the body frame, either as
// the tensor or as its principal moments and axes (see InertiaForm).
std::string inertial(const model::RigidBody<double>& b, InertiaForm form) {
  const Mat3& I = b.inertia;
  if (form == InertiaForm::kFullInertia) {
    return fmt::format("<inertial pos=\"{}\" mass=\"{}\" fullinertia=\"{} {} {} {} {} {}\"/>",
                       vec(b.com), num(b.mass), num(I(0, 0)), num(I(1, 1)), num(I(2, 2)),
                       num(I(0, 1)), num(I(0, 2)), num(I(1, 2)));
  }
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(I);
  Mat3 axes = eig.eigenvectors();
  if (axes.determinant() < 0.0) axes.col(2) = -axes.col(2);
  const Eigen::Quaterniond quat(axes);
  return fmt::format("<inertial pos=\"{}\" mass=\"{}\" quat=\"{} {} {} {}\" diaginertia=\"{}\"/>",
                     vec(b.com), num(b.mass), num(quat.w()), num(quat.x()), num(quat.y()),
                     num(quat.z()), vec(eig.eigenvalues()));
}

std::string capsule(const Vec3& from, const Vec3& to, const MjcfOptions& o) {
  if (!o.visual_geoms) return {};
  return fmt::format(
      "<geom type=\"capsule\" size=\"0.004\" fromto=\"{} {}\" contype=\"0\" conaffinity=\"0\" "
      "group=\"1\" rgba=\"0.6 0.65 0.7 1\"/>",
      vec(from), vec(to));
}

}  // namespace

std::string proximal_body_name(int i) { return fmt::format("proximal{}", i + 1); }
std::string distal_body_name(int i) { return fmt::format("distal{}", i + 1); }
std::string theta_joint_name(int i) { return fmt::format("theta{}", i + 1); }
std::string phi_joint_name(int i) { return fmt::format("phi{}", i + 1); }
std::string distal_site_name(int i) { return fmt::format("distal{}_s", i + 1); }
std::string platform_site_name(int i) { return fmt::format("platform_s{}", i + 1); }

std::string mechanism_mjcf(const model::Parameters<double>& p, const MjcfOptions& o) {
  for (int i = 0; i < 3; ++i) {
    check_body(p.proximal[i], proximal_body_name(i));
    check_body(p.distal[i], distal_body_name(i));
  }
  check_body(p.platform, kPlatformBody);
  check_body(p.payload, kPayloadBody);
  if (!p.gravity.allFinite()) throw std::invalid_argument("gravity: non-finite");
  if (!(o.anchor_radius > 0.0)) throw std::invalid_argument("anchor_radius must be > 0");

  const double r = o.anchor_radius;
  const Vec3 ex = Vec3::UnitX(), ey = Vec3::UnitY();
  std::string x;
  x += "<mujoco model=\"hipjoint\">\n";
  x += "  <compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n";
  x += fmt::format("  <option timestep=\"{}\" gravity=\"{}\" jacobian=\"dense\">\n",
                   num(o.timestep), vec(p.gravity));
  x += "    <flag contact=\"disable\"/>\n  </option>\n";
  x += "  <worldbody>\n";
  for (int i = 0; i < 3; ++i) {
    const Mat3 prox = proximal_home(i);
    const Mat3 dist = distal_home(i);
    const double armature =
        o.rotor_armature ? p.drive[i].rotor_inertia * p.drive[i].gear_ratio * p.drive[i].gear_ratio
                         : 0.0;
    // proximal_i: frame [N_i, P_i, N_i x P_i] with eq. 2's N_i; the hinge is the motor axis, its
    // x axis for chains 1, 2 and its -x axis for chain 3.
    x += fmt::format("    <body name=\"{}\" {}>\n", proximal_body_name(i), xyaxes(prox));
    x += fmt::format("      <joint name=\"{}\" type=\"hinge\" axis=\"{}\" armature=\"{}\"/>\n",
                     theta_joint_name(i), vec(prox.transpose() * kMotor[i]), num(armature));
    x += "      " + inertial(p.proximal[i], o.inertia) + "\n";
    x += "      " + capsule(r * ex, r * ey, o) + "\n";
    // distal_i: frame [P_i, S_i, P_i x S_i]; the hinge is its x axis P_i.
    x += fmt::format("      <body name=\"{}\" {}>\n", distal_body_name(i),
                     xyaxes(prox.transpose() * dist));
    x += fmt::format("        <joint name=\"{}\" type=\"hinge\" axis=\"1 0 0\"/>\n",
                     phi_joint_name(i));
    x += "        " + inertial(p.distal[i], o.inertia) + "\n";
    x += "        " + capsule(r * ex, r * ey, o) + "\n";
    x += fmt::format("        <site name=\"{}\" pos=\"{}\" size=\"0.006\"/>\n", distal_site_name(i),
                     vec(r * ey));
    if (i == 0) {
      // platform: frame R(q), hinge about S_1 = R s_1 = its y axis.
      x += fmt::format("        <body name=\"{}\" {}>\n", kPlatformBody, xyaxes(dist.transpose()));
      x += fmt::format("          <joint name=\"{}\" type=\"hinge\" axis=\"0 1 0\"/>\n", kPsiJoint);
      x += "          " + inertial(p.platform, o.inertia) + "\n";
      for (int k = 0; k < 3; ++k) {
        x += "          " + capsule(Vec3::Zero(), r * kS0[k], o) + "\n";
        x += fmt::format("          <site name=\"{}\" pos=\"{}\" size=\"0.006\"/>\n",
                         platform_site_name(k), vec(r * kS0[k]));
      }
      if (p.payload.mass > 0.0) {
        x += fmt::format("          <body name=\"{}\">\n", kPayloadBody);
        x += "            " + inertial(p.payload, o.inertia) + "\n";
        x += "          </body>\n";
      }
      x += "        </body>\n";
    }
    x += "      </body>\n    </body>\n";
  }
  x += "  </worldbody>\n  <equality>\n";
  for (int i = 1; i < 3; ++i) {
    // The point r S_i of distal_i (its local r e_y) coincides with the platform's r s_i.
    x += fmt::format(
        "    <connect name=\"close{}\" body1=\"{}\" body2=\"{}\" anchor=\"{}\" solref=\"{} {}\" "
        "solimp=\"{} {} {} {} {}\"/>\n",
        i + 1, distal_body_name(i), kPlatformBody, vec(r * ey), num(o.solref[0]), num(o.solref[1]),
        num(o.solimp[0]), num(o.solimp[1]), num(o.solimp[2]), num(o.solimp[3]), num(o.solimp[4]));
  }
  x += "  </equality>\n</mujoco>\n";
  return x;
}

}  // namespace hip::sim
