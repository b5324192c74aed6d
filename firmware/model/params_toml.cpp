// firmware/model/params_toml.cpp: TOML <-> Parameters<double> (see params_toml.hpp for the
// layout). toml++ does the parsing; this file maps keys to fields and validates the physics
// with the shared checks of parameter_checks.hpp (positive masses, symmetric positive definite
// inertia, ...) so a bad file fails with one line naming the key instead of producing a plant that
// silently misbehaves.
#include "firmware/model/params_toml.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <utility>

#include "firmware/model/default_parameters.hpp"
#include "firmware/model/parameter_checks.hpp"
#include "hal/linux/text_file.hpp"

namespace hip::model {
namespace {

std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a float";
    case toml::node_type::boolean:
      return "a boolean";
    default:
      return "a date/time";
  }
}

std::string fmt_double(double v) {
  std::array<char, 64> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  std::string s(buf.data(), res.ptr);
  if (std::isfinite(v) && s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

// A derived bound, to four significant figures (computed in float: its shortest double form is
// noise).
std::string fmt_bound(double v) {
  std::array<char, 32> buf{};
  std::snprintf(buf.data(), buf.size(), "%.4g", v);
  return buf.data();
}

class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    throw std::runtime_error(source_ + ": " + key + ": " + problem);
  }

  // Rejects keys of `t` not in `allowed` (a misspelt key must not be ignored silently).
  void only(const toml::table& t, const std::string& prefix,
            std::initializer_list<std::string_view> allowed) const {
    for (const auto& [k, v] : t) {
      bool ok = false;
      for (std::string_view a : allowed) ok = ok || (k.str() == a);
      if (!ok) fail(prefix + std::string(k.str()), "unknown key");
    }
  }

  const toml::table* sub(const toml::table& t, std::string_view name) const {
    const toml::node* n = t.get(name);
    if (n == nullptr) return nullptr;
    if (!n->is_table()) fail(std::string(name), "expected a table, got " + type_name(*n));
    return n->as_table();
  }

  double to_number(const toml::node& n, const std::string& key) const {
    double v = 0.0;
    if (const auto* i = n.as_integer()) {
      v = static_cast<double>(i->get());
    } else if (const auto* f = n.as_floating_point()) {
      v = f->get();
    } else {
      fail(key, "expected a number, got " + type_name(n));
    }
    if (!std::isfinite(v)) fail(key, "must be finite");
    return v;
  }

  void number(const toml::table& t, const std::string& prefix, std::string_view key,
              double& out) const {
    if (const toml::node* n = t.get(key)) out = to_number(*n, prefix + std::string(key));
  }

  // The [stops] and [homing] tables are not part of Parameters (parameter_checks.hpp checks
  // those): their values are checked as they are read.
  void positive(const toml::table& t, const std::string& prefix, std::string_view key,
                double& out) const {
    number(t, prefix, key, out);
    if (!(out > 0.0))
      fail(prefix + std::string(key), "must be positive (got " + fmt_double(out) + ")");
  }

  void non_negative(const toml::table& t, const std::string& prefix, std::string_view key,
                    double& out) const {
    number(t, prefix, key, out);
    if (!(out >= 0.0))
      fail(prefix + std::string(key), "must not be negative (got " + fmt_double(out) + ")");
  }

  const toml::array& array_of(const toml::node& n, const std::string& key, std::size_t size) const {
    if (!n.is_array())
      fail(key, "expected an array of " + std::to_string(size) + ", got " + type_name(n));
    const toml::array& a = *n.as_array();
    if (a.size() != size) {
      fail(key, "expected " + std::to_string(size) + " elements, got " + std::to_string(a.size()));
    }
    return a;
  }

  void vec3(const toml::table& t, const std::string& prefix, std::string_view key,
            Vec3<double>& out) const {
    const toml::node* n = t.get(key);
    if (n == nullptr) return;
    const std::string k = prefix + std::string(key);
    const toml::array& a = array_of(*n, k, 3);
    for (std::size_t i = 0; i < 3; ++i) {
      out(static_cast<int>(i)) = to_number(*a.get(i), k + "[" + std::to_string(i) + "]");
    }
  }

  void mat3(const toml::table& t, const std::string& prefix, std::string_view key,
            Mat3<double>& out) const {
    const toml::node* n = t.get(key);
    if (n == nullptr) return;
    const std::string k = prefix + std::string(key);
    const toml::array& rows = array_of(*n, k, 3);
    for (std::size_t r = 0; r < 3; ++r) {
      const std::string kr = k + "[" + std::to_string(r) + "]";
      const toml::array& row = array_of(*rows.get(r), kr, 3);
      for (std::size_t c = 0; c < 3; ++c) {
        out(static_cast<int>(r), static_cast<int>(c)) =
            to_number(*row.get(c), kr + "[" + std::to_string(c) + "]");
      }
    }
  }

  void body(const toml::table& root, const std::string& name, RigidBody<double>& b) const {
    const toml::table* t = sub(root, name);
    if (t == nullptr) return;
    const std::string prefix = name + ".";
    only(*t, prefix, {"mass", "com", "inertia"});
    number(*t, prefix, "mass", b.mass);
    vec3(*t, prefix, "com", b.com);
    mat3(*t, prefix, "inertia", b.inertia);
  }

  // The shared range and physical checks (parameter_checks.hpp) as this loader's error line.
  void check(const Parameters<double>& p) const {
    const ParamCheck c = check_parameters(p);
    if (c.ok()) return;
    std::string problem(problem_text(c.problem));
    switch (c.problem) {
      case ParamProblem::kNotPositive:
      case ParamProblem::kNegative:
        problem += " (got " + fmt_double(c.value) + ")";
        break;
      case ParamProblem::kNotPositiveDefinite:
        problem += " (smallest principal moment " + fmt_double(c.value) + ")";
        break;
      case ParamProblem::kCountsOutOfRange:
        problem += " (got " + std::to_string(static_cast<long long>(c.value)) + ")";
        break;
      case ParamProblem::kBelowHoldingGain:
        problem += " " + fmt_bound(c.limit) + " N m/rad of this rig (got " + fmt_double(c.value) +
                   "): the P term alone must hold its largest gravity torque within " +
                   fmt_double(kHoldErrorRad) + " rad";
        break;
      case ParamProblem::kAboveGainLimit:
        problem += " " + fmt_bound(c.limit) + " of a " + fmt_double(kMaxGainBandwidthHz) +
                   " Hz bandwidth (got " + fmt_double(c.value) + ")";
        break;
      case ParamProblem::kOutsideBand:
        problem += " " + fmt_double(kMinDerivativeCutoffHz) + ".." +
                   fmt_double(kMaxDerivativeCutoffHz) + " Hz (got " + fmt_double(c.value) + ")";
        break;
      default:
        break;
    }
    fail(std::string(c.key_view()), problem);
  }

 private:
  std::string source_;
};

}  // namespace

namespace {

void angle3(const Reader& rd, const toml::table& t, const std::string& prefix, std::string_view key,
            std::array<double, 3>& out) {
  Vec3<double> v(out[0], out[1], out[2]);
  rd.vec3(t, prefix, key, v);
  for (std::size_t i = 0; i < 3; ++i) out[i] = v(static_cast<int>(i));
}

HomingParameters<double> parse_homing(const toml::table& root, const Reader& rd) {
  HomingParameters<double> h;
  if (const toml::table* s = rd.sub(root, "stops")) {
    rd.only(*s, "stops.", {"lower", "upper", "stiffness", "damping"});
    angle3(rd, *s, "stops.", "lower", h.stops.lower);
    angle3(rd, *s, "stops.", "upper", h.stops.upper);
    rd.positive(*s, "stops.", "stiffness", h.stops.stiffness);
    rd.non_negative(*s, "stops.", "damping", h.stops.damping);
  }
  for (std::size_t i = 0; i < 3; ++i) {
    if (!(h.stops.lower[i] < h.stops.upper[i]))
      rd.fail("stops.lower[" + std::to_string(i) + "]", "must be below stops.upper");
  }
  if (const toml::table* t = rd.sub(root, "homing")) {
    rd.only(*t, "homing.",
            {"method", "switch_speed", "zero_speed", "acceleration", "current_threshold",
             "axis_timeout", "stop_tolerance", "index_angle"});
    if (const toml::node* n = t->get("method")) {
      const auto* i = n->as_integer();
      if (i == nullptr) rd.fail("homing.method", "expected an integer, got " + type_name(*n));
      const std::int64_t m = i->get();
      if (!(m >= -4 && m <= -1) && m != 37)
        rd.fail("homing.method", "must be -1, -2, -3, -4 or 37 (got " + std::to_string(m) + ")");
      h.method = static_cast<int>(m);
    }
    rd.positive(*t, "homing.", "switch_speed", h.switch_speed);
    rd.positive(*t, "homing.", "zero_speed", h.zero_speed);
    rd.positive(*t, "homing.", "acceleration", h.acceleration);
    rd.positive(*t, "homing.", "current_threshold", h.current_threshold);
    rd.positive(*t, "homing.", "axis_timeout", h.axis_timeout);
    rd.positive(*t, "homing.", "stop_tolerance", h.stop_tolerance);
    angle3(rd, *t, "homing.", "index_angle", h.index_angle);
  }
  return h;
}

toml::table parse_root(const std::string& text, const std::string& source_name);

// The [geometry] values are a record of what the compiled-in bodies were derived from
// (default_parameters.hpp), not inputs: the kinematics of a spherical mechanism need only its axis
// directions, and the model and the plant take every mass property from the body tables
// ([proximal_i], [distal_i], [platform], [payload]). A changed length or density would change
// nothing, silently, and deriving the bodies from it would give two sources for the same mass
// properties that can disagree. So a value must equal the compiled-in one; a value that is not
// positive is refused with the shared check's message first.
void fixed_geometry(const Reader& rd, const toml::table& g, std::string_view key, double& out) {
  const double fixed = out;
  rd.number(g, "geometry.", key, out);
  if (out == fixed || !(out > 0.0)) return;
  rd.fail("geometry." + std::string(key), fmt_double(out) + " differs from the mechanism's " +
                                              fmt_double(fixed) +
                                              ": [geometry] is fixed (the derivation of the "
                                              "compiled-in bodies); give the bodies' mass, com and "
                                              "inertia instead");
}

// [gains]: every key is needed (a tuned set is the whole set; `hipctl gains get --toml` prints
// one); the ranges are parameter_checks.hpp's, checked with the rest of the file.
void parse_gains(const toml::table& t, const Reader& rd, TunedGains<double>& out) {
  rd.only(t, "gains.", {"feedforward", "kp", "ki", "kd", "derivative_cutoff"});
  out.given = true;
  const toml::node* ff = t.get("feedforward");
  if (ff == nullptr) rd.fail("gains.feedforward", "missing (a [gains] table gives every key)");
  const auto* on = ff->as_boolean();
  if (on == nullptr) rd.fail("gains.feedforward", "expected true or false, got " + type_name(*ff));
  out.feedforward = on->get();
  static constexpr std::string_view kKeys[4] = {"kp", "ki", "kd", "derivative_cutoff"};
  for (int k = 0; k < 4; ++k) {
    if (t.get(kKeys[k]) == nullptr)
      rd.fail("gains." + std::string(kKeys[k]),
              "missing (a [gains] table gives every key, an array of 3: motors 1-3)");
    Vec3<double> v = Vec3<double>::Zero();
    rd.vec3(t, "gains.", kKeys[k], v);
    for (std::size_t i = 0; i < 3; ++i) {
      AxisGains<double>& a = out.axis[i];
      double* field[4] = {&a.kp, &a.ki, &a.kd, &a.derivative_cutoff_hz};
      *field[k] = v(static_cast<int>(i));
    }
  }
}

}  // namespace

HomingParameters<double> parse_homing_parameters(const std::string& text,
                                                 const std::string& source_name) {
  const toml::table root = parse_root(text, source_name);
  return parse_homing(root, Reader(source_name));
}

HomingParameters<double> load_homing_parameters(const std::string& path) {
  hal::TextFileResult file = hal::read_text_file(path, "parameter file");
  if (!file) throw std::runtime_error(file.error);
  return parse_homing_parameters(file.text, path);
}

namespace {

toml::table parse_root(const std::string& text, const std::string& source_name) {
  // toml++ asserts (undefined behaviour in a release build) on a NUL or a byte-order mark inside a
  // key; no valid TOML has either there, so they are refused before parsing. TOML 1.0 allows no
  // control character but tab, and line feed / carriage return as line ends, anywhere: not in
  // keys, not in strings (they must be escaped there), not in comments. So every other control
  // byte (0x00-0x1F, 0x7F) is refused here too, wherever it is. A BOM may only open the document.
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c == '\t' || c == '\n' || (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n'))
      continue;
    if (c >= 0x20 && c != 0x7F) continue;
    const std::size_t line =
        1 + static_cast<std::size_t>(
                std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(i), '\n'));
    char what[48];
    if (c == 0) {
      std::snprintf(what, sizeof what, "NUL");
    } else {
      std::snprintf(what, sizeof what, "the control character 0x%02X", c);
    }
    throw std::runtime_error(source_name + ": byte " + std::to_string(i + 1) + " (line " +
                             std::to_string(line) + ") is " + what +
                             " (not TOML text: TOML allows only tab and line ends)");
  }
  if (const auto bom = text.find("\xEF\xBB\xBF", 1); bom != std::string::npos) {
    throw std::runtime_error(source_name + ": byte " + std::to_string(bom + 1) +
                             " starts a byte-order mark inside the text (not TOML)");
  }
  toml::table root;
  try {
    root = toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    std::ostringstream msg;
    msg << source_name << ":" << e.source().begin.line << ":" << e.source().begin.column
        << ": TOML syntax error: " << e.description();
    throw std::runtime_error(msg.str());
  }
  return root;
}

}  // namespace

Parameters<double> parse_parameters(const std::string& text, const std::string& source_name) {
  const toml::table root = parse_root(text, source_name);
  const Reader rd(source_name);
  Parameters<double> p = default_parameters<double>();
  rd.only(root, "",
          {"supply_voltage", "current_limit", "gravity",  "geometry", "proximal_1", "proximal_2",
           "proximal_3",     "distal_1",      "distal_2", "distal_3", "platform",   "payload",
           "drive_1",        "drive_2",       "drive_3",  "motor",    "encoder",    "brake",
           "gains",          "stops",         "homing"});
  rd.number(root, "", "supply_voltage", p.supply_voltage);
  rd.number(root, "", "current_limit", p.current_limit);
  rd.vec3(root, "", "gravity", p.gravity);

  if (const toml::table* g = rd.sub(root, "geometry")) {
    rd.only(*g, "geometry.", {"l1", "l2", "l3", "l4", "width", "thickness", "density"});
    Geometry<double>& G = p.geometry;
    for (auto [key, field] : {std::pair<std::string_view, double*>{"l1", &G.l1},
                              {"l2", &G.l2},
                              {"l3", &G.l3},
                              {"l4", &G.l4},
                              {"width", &G.width},
                              {"thickness", &G.thickness},
                              {"density", &G.density}}) {
      fixed_geometry(rd, *g, key, *field);
    }
  }
  for (std::size_t i = 0; i < 3; ++i) {
    const std::string n = std::to_string(i + 1);
    rd.body(root, "proximal_" + n, p.proximal[i]);
    rd.body(root, "distal_" + n, p.distal[i]);
  }
  rd.body(root, "platform", p.platform);
  rd.body(root, "payload", p.payload);
  for (std::size_t i = 0; i < 3; ++i) {
    const std::string name = "drive_" + std::to_string(i + 1);
    const toml::table* d = rd.sub(root, name);
    if (d == nullptr) continue;
    const std::string pre = name + ".";
    Drive<double>& dr = p.drive[i];
    rd.only(*d, pre, {"rotor_inertia", "gear_ratio", "gear_efficiency", "viscous", "coulomb"});
    rd.number(*d, pre, "rotor_inertia", dr.rotor_inertia);
    rd.number(*d, pre, "gear_ratio", dr.gear_ratio);
    rd.number(*d, pre, "gear_efficiency", dr.gear_efficiency);
    rd.number(*d, pre, "viscous", dr.viscous);
    rd.number(*d, pre, "coulomb", dr.coulomb);
  }
  if (const toml::table* m = rd.sub(root, "motor")) {
    Motor<double>& mo = p.motor;
    rd.only(*m, "motor.",
            {"resistance", "inductance", "torque_constant", "nominal_current", "nominal_torque",
             "stall_torque", "no_load_speed", "no_load_current", "nominal_voltage",
             "thermal_time_constant_winding"});
    rd.number(*m, "motor.", "resistance", mo.resistance);
    rd.number(*m, "motor.", "inductance", mo.inductance);
    rd.number(*m, "motor.", "torque_constant", mo.torque_constant);
    rd.number(*m, "motor.", "nominal_current", mo.nominal_current);
    rd.number(*m, "motor.", "nominal_torque", mo.nominal_torque);
    rd.number(*m, "motor.", "stall_torque", mo.stall_torque);
    rd.number(*m, "motor.", "no_load_speed", mo.no_load_speed);
    rd.number(*m, "motor.", "no_load_current", mo.no_load_current);
    rd.number(*m, "motor.", "nominal_voltage", mo.nominal_voltage);
    rd.number(*m, "motor.", "thermal_time_constant_winding", mo.thermal_time_constant_winding);
  }
  if (const toml::table* e = rd.sub(root, "encoder")) {
    rd.only(*e, "encoder.", {"counts_per_turn", "absolute"});
    if (const toml::node* n = e->get("absolute")) {
      const auto* b = n->as_boolean();
      if (b == nullptr) rd.fail("encoder.absolute", "expected true or false, got " + type_name(*n));
      p.encoder.absolute = b->get();
    }
    if (const toml::node* n = e->get("counts_per_turn")) {
      const auto* i = n->as_integer();
      if (i == nullptr)
        rd.fail("encoder.counts_per_turn", "expected an integer, got " + type_name(*n));
      if (!counts_per_turn_ok(i->get())) {
        rd.fail("encoder.counts_per_turn",
                std::string(problem_text(ParamProblem::kCountsOutOfRange)) + " (got " +
                    std::to_string(i->get()) + ")");
      }
      p.encoder.counts_per_turn = static_cast<int>(i->get());
    }
  }
  if (const toml::table* b = rd.sub(root, "brake")) {
    rd.only(*b, "brake.", {"fitted", "holding_torque", "engage_time", "release_time"});
    if (const toml::node* n = b->get("fitted")) {
      const auto* v = n->as_boolean();
      if (v == nullptr) rd.fail("brake.fitted", "expected true or false, got " + type_name(*n));
      p.brake.fitted = v->get();
    }
    rd.number(*b, "brake.", "holding_torque", p.brake.holding_torque);
    rd.number(*b, "brake.", "engage_time", p.brake.engage_time);
    rd.number(*b, "brake.", "release_time", p.brake.release_time);
  }
  if (const toml::table* g = rd.sub(root, "gains")) parse_gains(*g, rd, p.gains);
  (void)parse_homing(root, rd);  // checked here too: a bad [homing] fails every loader
  rd.check(p);
  return p;
}

Parameters<double> load_parameters(const std::string& path) {
  hal::TextFileResult file = hal::read_text_file(path, "parameter file");
  if (!file) throw std::runtime_error(file.error);
  return parse_parameters(file.text, path);
}

namespace {

std::string vec_toml(const Vec3<double>& v) {
  // Appended piecewise: GCC 12 flags '"[" + std::string' with a false -Wrestrict.
  std::string s = "[";
  s.append(fmt_double(v(0))).append(", ").append(fmt_double(v(1))).append(", ");
  s.append(fmt_double(v(2))).append("]");
  return s;
}

void body_toml(std::ostringstream& o, const std::string& name, const RigidBody<double>& b) {
  o << "\n[" << name << "]\n";
  o << "mass = " << fmt_double(b.mass) << "\n";
  o << "com = " << vec_toml(b.com) << "\n";
  o << "inertia = [" << vec_toml(b.inertia.row(0).transpose()) << ", "
    << vec_toml(b.inertia.row(1).transpose()) << ", " << vec_toml(b.inertia.row(2).transpose())
    << "]\n";
}

}  // namespace

std::string gains_toml(const TunedGains<double>& g) {
  auto row = [&g](double AxisGains<double>::*f) {
    return vec_toml(Vec3<double>(g.axis[0].*f, g.axis[1].*f, g.axis[2].*f));
  };
  std::ostringstream o;
  o << "[gains]\nfeedforward = " << (g.feedforward ? "true" : "false")
    << "\nkp = " << row(&AxisGains<double>::kp) << "\nki = " << row(&AxisGains<double>::ki)
    << "\nkd = " << row(&AxisGains<double>::kd)
    << "\nderivative_cutoff = " << row(&AxisGains<double>::derivative_cutoff_hz) << "\n";
  return o.str();
}

std::string to_toml(const Parameters<double>& p) {
  std::ostringstream o;
  o << "supply_voltage = " << fmt_double(p.supply_voltage) << "\n";
  o << "current_limit = " << fmt_double(p.current_limit) << "\n";
  o << "gravity = " << vec_toml(p.gravity) << "\n";
  const Geometry<double>& g = p.geometry;
  o << "\n[geometry]\n";
  o << "l1 = " << fmt_double(g.l1) << "\nl2 = " << fmt_double(g.l2) << "\nl3 = " << fmt_double(g.l3)
    << "\nl4 = " << fmt_double(g.l4) << "\nwidth = " << fmt_double(g.width)
    << "\nthickness = " << fmt_double(g.thickness) << "\ndensity = " << fmt_double(g.density)
    << "\n";
  for (std::size_t i = 0; i < 3; ++i)
    body_toml(o, "proximal_" + std::to_string(i + 1), p.proximal[i]);
  for (std::size_t i = 0; i < 3; ++i) body_toml(o, "distal_" + std::to_string(i + 1), p.distal[i]);
  body_toml(o, "platform", p.platform);
  body_toml(o, "payload", p.payload);
  for (std::size_t i = 0; i < 3; ++i) {
    const Drive<double>& d = p.drive[i];
    o << "\n[drive_" << i + 1 << "]\n";
    o << "rotor_inertia = " << fmt_double(d.rotor_inertia)
      << "\ngear_ratio = " << fmt_double(d.gear_ratio)
      << "\ngear_efficiency = " << fmt_double(d.gear_efficiency)
      << "\nviscous = " << fmt_double(d.viscous) << "\ncoulomb = " << fmt_double(d.coulomb) << "\n";
  }
  const Motor<double>& m = p.motor;
  o << "\n[motor]\n";
  o << "resistance = " << fmt_double(m.resistance) << "\ninductance = " << fmt_double(m.inductance)
    << "\ntorque_constant = " << fmt_double(m.torque_constant)
    << "\nnominal_current = " << fmt_double(m.nominal_current)
    << "\nnominal_torque = " << fmt_double(m.nominal_torque)
    << "\nstall_torque = " << fmt_double(m.stall_torque)
    << "\nno_load_speed = " << fmt_double(m.no_load_speed)
    << "\nno_load_current = " << fmt_double(m.no_load_current)
    << "\nnominal_voltage = " << fmt_double(m.nominal_voltage)
    << "\nthermal_time_constant_winding = " << fmt_double(m.thermal_time_constant_winding) << "\n";
  o << "\n[encoder]\ncounts_per_turn = " << p.encoder.counts_per_turn
    << "\nabsolute = " << (p.encoder.absolute ? "true" : "false") << "\n";
  o << "\n[brake]\nfitted = " << (p.brake.fitted ? "true" : "false")
    << "\nholding_torque = " << fmt_double(p.brake.holding_torque)
    << "\nengage_time = " << fmt_double(p.brake.engage_time)
    << "\nrelease_time = " << fmt_double(p.brake.release_time) << "\n";
  if (p.gains.given) o << "\n" << gains_toml(p.gains);
  return o.str();
}

namespace {

bool same_body(const RigidBody<double>& a, const RigidBody<double>& b) {
  return a.mass == b.mass && a.com == b.com && a.inertia == b.inertia;
}

}  // namespace

bool identical(const Parameters<double>& a, const Parameters<double>& b) {
  const Geometry<double>&ga = a.geometry, &gb = b.geometry;
  bool same = ga.l1 == gb.l1 && ga.l2 == gb.l2 && ga.l3 == gb.l3 && ga.l4 == gb.l4 &&
              ga.width == gb.width && ga.thickness == gb.thickness && ga.density == gb.density;
  for (std::size_t i = 0; i < 3; ++i) {
    same = same && same_body(a.proximal[i], b.proximal[i]) && same_body(a.distal[i], b.distal[i]);
    const Drive<double>&da = a.drive[i], &db = b.drive[i];
    same = same && da.rotor_inertia == db.rotor_inertia && da.gear_ratio == db.gear_ratio &&
           da.gear_efficiency == db.gear_efficiency && da.viscous == db.viscous &&
           da.coulomb == db.coulomb;
  }
  const Motor<double>&ma = a.motor, &mb = b.motor;
  same = same && same_body(a.platform, b.platform) && same_body(a.payload, b.payload) &&
         ma.resistance == mb.resistance && ma.inductance == mb.inductance &&
         ma.torque_constant == mb.torque_constant && ma.nominal_current == mb.nominal_current &&
         ma.nominal_torque == mb.nominal_torque && ma.stall_torque == mb.stall_torque &&
         ma.no_load_speed == mb.no_load_speed && ma.no_load_current == mb.no_load_current &&
         ma.nominal_voltage == mb.nominal_voltage &&
         ma.thermal_time_constant_winding == mb.thermal_time_constant_winding &&
         a.encoder.counts_per_turn == b.encoder.counts_per_turn &&
         a.encoder.absolute == b.encoder.absolute && a.supply_voltage == b.supply_voltage &&
         a.current_limit == b.current_limit && a.gravity == b.gravity &&
         a.brake.fitted == b.brake.fitted && a.brake.holding_torque == b.brake.holding_torque &&
         a.brake.engage_time == b.brake.engage_time &&
         a.brake.release_time == b.brake.release_time && a.gains.given == b.gains.given;
  if (same && a.gains.given) {
    same = a.gains.feedforward == b.gains.feedforward;
    for (std::size_t i = 0; i < 3; ++i) {
      const AxisGains<double>&ga = a.gains.axis[i], &gb = b.gains.axis[i];
      same = same && ga.kp == gb.kp && ga.ki == gb.ki && ga.kd == gb.kd &&
             ga.derivative_cutoff_hz == gb.derivative_cutoff_hz;
    }
  }
  return same;
}

}  // namespace hip::model
