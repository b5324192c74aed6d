// firmware/model/parameter_checks.hpp: the one set of range and physical validity checks of a
// parameter set, used by the TOML loader (params_toml.cpp turns a problem into its error line) and
// by the binary parameter record (param_record.hpp: a record uploaded to the MCU or read from its
// flash at boot). No heap, no exceptions: the key is built into a fixed buffer.
//
// The checks, in the TOML file's order (the first problem is the one reported): every number
// finite; supply voltage, current limit, link lengths, cross-section and density positive; each
// body's mass positive (the payload's may be zero), its inertia symmetric, positive definite with
// principal moments that satisfy the triangle inequality I1 + I2 >= I3 (a massless payload must
// have zero inertia); rotor inertia, viscous and Coulomb friction not negative, gear ratio
// positive, efficiency in (0, 1]; every motor figure positive (no-load current not negative);
// encoder counts per turn a positive integer up to 2^30; tuned gains ([gains], when given) finite
// and within gain_bounds.hpp's ranges for this mechanism: kp positive and at least the holding
// gain, at most the 50 Hz gains; ki and kd not negative and at most those; the derivative cutoff
// within its band (checked last: the bounds need a physical mechanism).
#pragma once

#include <Eigen/Eigenvalues>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "firmware/model/gain_bounds.hpp"
#include "firmware/model/parameters.hpp"

namespace hip::model {

enum class ParamProblem : std::uint8_t {
  kNone = 0,
  kNotFinite = 1,
  kNotPositive = 2,
  kNegative = 3,
  kAboveOne = 4,
  kNotSymmetric = 5,
  kMasslessWithInertia = 6,
  kNotPositiveDefinite = 7,
  kTriangleInequality = 8,
  kCountsOutOfRange = 9,
  kBelowHoldingGain = 10,  // kp below what holds the gravity load (limit: the bound)
  kAboveGainLimit = 11,    // a gain above the 50 Hz bandwidth's (limit: the bound)
  kOutsideBand = 12,       // derivative cutoff outside its band
};

struct ParamCheck {
  ParamProblem problem = ParamProblem::kNone;
  std::array<char, 48> key{};  // NUL-terminated, e.g. "proximal_2.inertia"
  double value = 0;  // the offending number (smallest principal moment for kNotPositiveDefinite)
  double limit = 0;  // the bound it broke (gains)
  bool ok() const noexcept { return problem == ParamProblem::kNone; }
  std::string_view key_view() const noexcept { return std::string_view(key.data()); }
};

// The problem's wording, without the value (params_toml.cpp appends "(got X)" where it applies).
constexpr std::string_view problem_text(ParamProblem p) noexcept {
  switch (p) {
    case ParamProblem::kNone:
      return "ok";
    case ParamProblem::kNotFinite:
      return "must be finite";
    case ParamProblem::kNotPositive:
      return "must be positive";
    case ParamProblem::kNegative:
      return "must not be negative";
    case ParamProblem::kAboveOne:
      return "must be at most 1";
    case ParamProblem::kNotSymmetric:
      return "not symmetric";
    case ParamProblem::kMasslessWithInertia:
      return "must be zero for a body of zero mass";
    case ParamProblem::kNotPositiveDefinite:
      return "not positive definite";
    case ParamProblem::kTriangleInequality:
      return "principal moments violate I1 + I2 >= I3 (no real body has them)";
    case ParamProblem::kCountsOutOfRange:
      return "must be a positive integer";
    case ParamProblem::kBelowHoldingGain:
      return "below the holding gain";
    case ParamProblem::kAboveGainLimit:
      return "above the gain limit";
    case ParamProblem::kOutsideBand:
      return "outside the derivative cutoff band";
  }
  return "unknown problem";
}

// The encoder's resolution as the TOML file gives it (a 64-bit integer) or the record carries it.
constexpr bool counts_per_turn_ok(std::int64_t counts) noexcept {
  return counts > 0 && counts <= (1 << 30);
}

namespace detail {

class Checker {
 public:
  ParamCheck result{};

  bool failed() const noexcept { return !result.ok(); }

  void fail(std::string_view prefix, std::string_view name, ParamProblem p, double v) noexcept {
    if (failed()) return;  // keep the first
    result.problem = p;
    result.value = v;
    std::size_t n = 0;
    for (std::string_view part : {prefix, name}) {
      for (char c : part) {
        if (n + 1 < result.key.size()) result.key[n++] = c;
      }
    }
    result.key[n] = '\0';
  }
  void finite(std::string_view prefix, std::string_view name, double v) noexcept {
    if (!std::isfinite(v)) fail(prefix, name, ParamProblem::kNotFinite, v);
  }
  void positive(std::string_view prefix, std::string_view name, double v) noexcept {
    finite(prefix, name, v);
    if (!(v > 0.0)) fail(prefix, name, ParamProblem::kNotPositive, v);
  }
  void non_negative(std::string_view prefix, std::string_view name, double v) noexcept {
    finite(prefix, name, v);
    if (!(v >= 0.0)) fail(prefix, name, ParamProblem::kNegative, v);
  }
  template <typename M>
  void all_finite(std::string_view prefix, std::string_view name, const M& m) noexcept {
    for (Eigen::Index i = 0; i < m.size(); ++i) finite(prefix, name, m.data()[i]);
  }

  void bound(std::string_view key, std::size_t axis, ParamProblem p, double v,
             double limit) noexcept {
    if (failed()) return;
    std::array<char, 4> idx{'[', static_cast<char>('0' + axis), ']', '\0'};
    fail(key, std::string_view(idx.data(), 3), p, v);
    result.limit = limit;
  }

  void gains(const Parameters<double>& p) noexcept {
    const GainBounds b = gain_bounds(p);
    for (std::size_t i = 0; i < 3; ++i) {
      const AxisGains<double>& g = p.gains.axis[i];
      const double v[4] = {g.kp, g.ki, g.kd, g.derivative_cutoff_hz};
      static constexpr std::string_view kKey[4] = {"gains.kp", "gains.ki", "gains.kd",
                                                   "gains.derivative_cutoff"};
      for (int k = 0; k < 4; ++k) {
        if (!std::isfinite(v[k])) bound(kKey[k], i, ParamProblem::kNotFinite, v[k], 0);
      }
      if (g.kp < b.kp_min[i]) bound(kKey[0], i, ParamProblem::kBelowHoldingGain, g.kp, b.kp_min[i]);
      if (!(g.kp > 0.0)) bound(kKey[0], i, ParamProblem::kNotPositive, g.kp, b.kp_min[i]);
      if (g.kp > b.kp_max[i]) bound(kKey[0], i, ParamProblem::kAboveGainLimit, g.kp, b.kp_max[i]);
      if (!(g.ki >= 0.0)) bound(kKey[1], i, ParamProblem::kNegative, g.ki, 0);
      if (g.ki > b.ki_max[i]) bound(kKey[1], i, ParamProblem::kAboveGainLimit, g.ki, b.ki_max[i]);
      if (!(g.kd >= 0.0)) bound(kKey[2], i, ParamProblem::kNegative, g.kd, 0);
      if (g.kd > b.kd_max[i]) bound(kKey[2], i, ParamProblem::kAboveGainLimit, g.kd, b.kd_max[i]);
      if (!(g.derivative_cutoff_hz >= b.cutoff_min_hz && g.derivative_cutoff_hz <= b.cutoff_max_hz))
        bound(kKey[3], i, ParamProblem::kOutsideBand, g.derivative_cutoff_hz, b.cutoff_max_hz);
    }
  }

  void body(std::string_view name, const RigidBody<double>& b, bool may_be_massless) noexcept {
    if (failed()) return;
    // The body's name with its dot, e.g. "distal_2."
    std::array<char, 24> pre{};
    std::size_t n = 0;
    for (char c : name) {
      if (n + 2 < pre.size()) pre[n++] = c;
    }
    pre[n++] = '.';
    const std::string_view prefix(pre.data(), n);
    finite(prefix, "mass", b.mass);
    all_finite(prefix, "com", b.com);
    all_finite(prefix, "inertia", b.inertia);
    if (may_be_massless ? !(b.mass >= 0.0) : !(b.mass > 0.0)) {
      fail(prefix, "mass", may_be_massless ? ParamProblem::kNegative : ParamProblem::kNotPositive,
           b.mass);
    }
    if (failed()) return;
    const double scale = b.inertia.cwiseAbs().maxCoeff();
    if ((b.inertia - b.inertia.transpose()).cwiseAbs().maxCoeff() > 1e-12 * scale) {
      return fail(prefix, "inertia", ParamProblem::kNotSymmetric, 0.0);
    }
    if (b.mass == 0.0) {
      if (scale != 0.0) fail(prefix, "inertia", ParamProblem::kMasslessWithInertia, scale);
      return;
    }
    const Eigen::SelfAdjointEigenSolver<Mat3<double>> eig(b.inertia, Eigen::EigenvaluesOnly);
    const Vec3<double> ev = eig.eigenvalues();
    if (!(ev.minCoeff() > 0.0))
      return fail(prefix, "inertia", ParamProblem::kNotPositiveDefinite, ev.minCoeff());
    if (ev(0) + ev(1) < ev(2) * (1.0 - 1e-9))
      fail(prefix, "inertia", ParamProblem::kTriangleInequality, ev(2));
  }
};

}  // namespace detail

inline ParamCheck check_parameters(const Parameters<double>& p) noexcept {
  detail::Checker c;
  c.positive("", "supply_voltage", p.supply_voltage);
  c.positive("", "current_limit", p.current_limit);
  c.all_finite("", "gravity", p.gravity);
  const Geometry<double>& g = p.geometry;
  c.positive("geometry.", "l1", g.l1);
  c.positive("geometry.", "l2", g.l2);
  c.positive("geometry.", "l3", g.l3);
  c.positive("geometry.", "l4", g.l4);
  c.positive("geometry.", "width", g.width);
  c.positive("geometry.", "thickness", g.thickness);
  c.positive("geometry.", "density", g.density);
  static constexpr std::array<std::string_view, 3> kProximal{"proximal_1", "proximal_2",
                                                             "proximal_3"};
  static constexpr std::array<std::string_view, 3> kDistal{"distal_1", "distal_2", "distal_3"};
  static constexpr std::array<std::string_view, 3> kDrive{"drive_1.", "drive_2.", "drive_3."};
  for (std::size_t i = 0; i < 3; ++i) {
    c.body(kProximal[i], p.proximal[i], false);
    c.body(kDistal[i], p.distal[i], false);
  }
  c.body("platform", p.platform, false);
  c.body("payload", p.payload, true);
  for (std::size_t i = 0; i < 3; ++i) {
    const Drive<double>& d = p.drive[i];
    c.non_negative(kDrive[i], "rotor_inertia", d.rotor_inertia);
    c.positive(kDrive[i], "gear_ratio", d.gear_ratio);
    c.positive(kDrive[i], "gear_efficiency", d.gear_efficiency);
    if (d.gear_efficiency > 1.0)
      c.fail(kDrive[i], "gear_efficiency", ParamProblem::kAboveOne, d.gear_efficiency);
    c.non_negative(kDrive[i], "viscous", d.viscous);
    c.non_negative(kDrive[i], "coulomb", d.coulomb);
  }
  const Motor<double>& m = p.motor;
  c.positive("motor.", "resistance", m.resistance);
  c.positive("motor.", "inductance", m.inductance);
  c.positive("motor.", "torque_constant", m.torque_constant);
  c.positive("motor.", "nominal_current", m.nominal_current);
  c.positive("motor.", "nominal_torque", m.nominal_torque);
  c.positive("motor.", "stall_torque", m.stall_torque);
  c.positive("motor.", "no_load_speed", m.no_load_speed);
  c.non_negative("motor.", "no_load_current", m.no_load_current);
  c.positive("motor.", "nominal_voltage", m.nominal_voltage);
  c.positive("motor.", "thermal_time_constant_winding", m.thermal_time_constant_winding);
  if (!counts_per_turn_ok(p.encoder.counts_per_turn)) {
    c.fail("encoder.", "counts_per_turn", ParamProblem::kCountsOutOfRange,
           p.encoder.counts_per_turn);
  }
  c.positive("brake.", "holding_torque", p.brake.holding_torque);
  c.non_negative("brake.", "engage_time", p.brake.engage_time);
  c.non_negative("brake.", "release_time", p.brake.release_time);
  if (p.gains.given && !c.failed()) c.gains(p);
  return c.result;
}

}  // namespace hip::model
