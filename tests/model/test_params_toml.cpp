// tests/model/test_params_toml.cpp: the TOML parameter files load to exactly the compiled-in
// defaults, round-trip bit-exactly, and every bad input fails with one line naming file, key
// and problem.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>
#include <string>

#include "firmware/model/default_parameters.hpp"
#include "firmware/model/params_toml.hpp"
#include "model_test_fixtures.hpp"

namespace hip::model {
namespace {

const std::string kConfigDir = HIP_CONFIG_DIR;

// cast_parameters (the MCU's node builds its float controller from the double parameters): every
// field arrives, to float precision, and back.
TEST(ParamsCast, FloatAndBackKeepsEveryField) {
  const Parameters<double> p = leg_payload_parameters<double>();
  const Parameters<float> f = cast_parameters<float>(p);
  const Parameters<double> r = cast_parameters<double>(f);
  auto near = [](double a, double b) {
    return std::abs(a - b) <= 1e-6 * std::max(1.0, std::abs(a));
  };
  auto body_near = [&](const RigidBody<double>& a, const RigidBody<double>& b) {
    return near(a.mass, b.mass) && (a.com - b.com).cwiseAbs().maxCoeff() < 1e-7 &&
           (a.inertia - b.inertia).cwiseAbs().maxCoeff() < 1e-9;
  };
  const Geometry<double>& g = p.geometry;
  const Geometry<double>& h = r.geometry;
  EXPECT_TRUE(near(g.l1, h.l1) && near(g.l2, h.l2) && near(g.l3, h.l3) && near(g.l4, h.l4) &&
              near(g.width, h.width) && near(g.thickness, h.thickness) &&
              near(g.density, h.density));
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_TRUE(body_near(p.proximal[i], r.proximal[i])) << i;
    EXPECT_TRUE(body_near(p.distal[i], r.distal[i])) << i;
    const Drive<double>& d = p.drive[i];
    const Drive<double>& e = r.drive[i];
    EXPECT_TRUE(near(d.rotor_inertia, e.rotor_inertia) && near(d.gear_ratio, e.gear_ratio) &&
                near(d.gear_efficiency, e.gear_efficiency) && near(d.viscous, e.viscous) &&
                near(d.coulomb, e.coulomb))
        << i;
  }
  EXPECT_TRUE(body_near(p.platform, r.platform));
  EXPECT_GT(p.payload.mass, 0.0);
  EXPECT_TRUE(body_near(p.payload, r.payload));
  const Motor<double>& m = p.motor;
  const Motor<double>& n = r.motor;
  EXPECT_TRUE(
      near(m.resistance, n.resistance) && near(m.inductance, n.inductance) &&
      near(m.torque_constant, n.torque_constant) && near(m.nominal_current, n.nominal_current) &&
      near(m.nominal_torque, n.nominal_torque) && near(m.stall_torque, n.stall_torque) &&
      near(m.no_load_speed, n.no_load_speed) && near(m.no_load_current, n.no_load_current) &&
      near(m.nominal_voltage, n.nominal_voltage) &&
      near(m.thermal_time_constant_winding, n.thermal_time_constant_winding));
  EXPECT_EQ(r.encoder.counts_per_turn, p.encoder.counts_per_turn);
  EXPECT_EQ(r.encoder.absolute, p.encoder.absolute);
  EXPECT_TRUE(near(r.supply_voltage, p.supply_voltage) && near(r.current_limit, p.current_limit));
  EXPECT_LT((r.gravity - p.gravity).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(ParamsToml, DefaultFileIsExactlyTheCompiledInDefaults) {
  EXPECT_TRUE(
      identical(load_parameters(kConfigDir + "/default.toml"), default_parameters<double>()));
}

TEST(ParamsToml, LegPayloadFileIsExactlyLegPayloadParameters) {
  EXPECT_TRUE(identical(load_parameters(kConfigDir + "/leg_payload.toml"),
                        leg_payload_parameters<double>()));
}

TEST(ParamsToml, ToTomlRoundTripsBitExactly) {
  for (const Parameters<double>& p :
       {default_parameters<double>(), leg_payload_parameters<double>(), test::rich_parameters()}) {
    EXPECT_TRUE(identical(parse_parameters(to_toml(p), "roundtrip"), p));
  }
  Parameters<double> changed = default_parameters<double>();
  changed.drive[1].coulomb = std::nextafter(changed.drive[1].coulomb, 1.0);
  EXPECT_FALSE(identical(changed, default_parameters<double>()));
}

TEST(ParamsToml, MissingKeysKeepTheDefaults) {
  const Parameters<double> p = parse_parameters(
      "[payload]\nmass = 2\ncom = [0, 0, -0.1]\ninertia = [[0.01, 0, 0], [0, 0.01, 0], [0, 0, "
      "0.002]]\n",
      "payload_only.toml");
  Parameters<double> expect = default_parameters<double>();
  expect.payload.mass = 2.0;
  expect.payload.com = Vec3<double>(0, 0, -0.1);
  expect.payload.inertia = Vec3<double>(0.01, 0.01, 0.002).asDiagonal();
  EXPECT_TRUE(identical(p, expect));
  EXPECT_TRUE(identical(parse_parameters("", "empty.toml"), default_parameters<double>()));
}

TEST(ParamsToml, EncoderKindIsIncrementalUnlessSaid) {
  EXPECT_FALSE(default_parameters<double>().encoder.absolute);
  EXPECT_FALSE(
      parse_parameters("[encoder]\ncounts_per_turn = 4096\n", "inc.toml").encoder.absolute);
  const Parameters<double> a = parse_parameters("[encoder]\nabsolute = true\n", "abs.toml");
  EXPECT_TRUE(a.encoder.absolute);
  EXPECT_FALSE(identical(a, default_parameters<double>()));
  EXPECT_TRUE(identical(parse_parameters(to_toml(a), "back.toml"), a));
}

std::string error_of(const std::string& text) {
  try {
    parse_parameters(text, "bad.toml");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "no error";
}

TEST(ParamsToml, MissingFileNamesTheFile) {
  try {
    load_parameters("/nonexistent/dir/params.toml");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(
        std::string(e.what()),
        "/nonexistent/dir/params.toml: cannot open parameter file (No such file or directory)");
  }
}

TEST(ParamsToml, SyntaxErrorGivesLineAndColumn) {
  const std::string msg = error_of("current_limit = 15\n[motor]\nresistance = = 0.3\n");
  EXPECT_EQ(msg.rfind("bad.toml:3:", 0), 0u) << msg;
  EXPECT_NE(msg.find("TOML syntax error"), std::string::npos) << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
}

TEST(ParamsToml, FileSyntaxErrorNamesTheFile) {
  const std::string path = ::testing::TempDir() + "/model_bad_syntax.toml";
  std::ofstream(path) << "[payload\nmass = 1\n";
  try {
    load_parameters(path);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ":1:", 0), 0u) << e.what();
  }
}

TEST(ParamsToml, WrongTypeNamesKeyAndTypes) {
  EXPECT_EQ(error_of("[payload]\nmass = \"heavy\"\n"),
            "bad.toml: payload.mass: expected a number, got a string");
  EXPECT_EQ(error_of("gravity = 9.81\n"), "bad.toml: gravity: expected an array of 3, got a float");
  EXPECT_EQ(error_of("gravity = [0, 0]\n"), "bad.toml: gravity: expected 3 elements, got 2");
  EXPECT_EQ(error_of("motor = 3\n"), "bad.toml: motor: expected a table, got an integer");
  EXPECT_EQ(error_of("[encoder]\ncounts_per_turn = 4096.0\n"),
            "bad.toml: encoder.counts_per_turn: expected an integer, got a float");
  EXPECT_EQ(error_of("[encoder]\nabsolute = 1\n"),
            "bad.toml: encoder.absolute: expected true or false, got an integer");
  EXPECT_EQ(error_of("[platform]\ninertia = [[1, 0, 0], [0, 1, 0], [0, 0, true]]\n"),
            "bad.toml: platform.inertia[2][2]: expected a number, got a boolean");
  EXPECT_EQ(error_of("current_limit = nan\n"), "bad.toml: current_limit: must be finite");
}

TEST(ParamsToml, UnknownKeysAreRejected) {
  EXPECT_EQ(error_of("[payload]\nmas = 2\n"), "bad.toml: payload.mas: unknown key");
  EXPECT_EQ(error_of("supply_votage = 24\n"), "bad.toml: supply_votage: unknown key");
  EXPECT_EQ(error_of("[drive_4]\ngear_ratio = 2\n"), "bad.toml: drive_4: unknown key");
}

TEST(ParamsToml, NonPhysicalValuesAreRejected) {
  EXPECT_EQ(error_of("[distal_2]\nmass = 0\n"),
            "bad.toml: distal_2.mass: must be positive (got 0.0)");
  EXPECT_EQ(error_of("[payload]\nmass = -1\n"),
            "bad.toml: payload.mass: must not be negative (got -1.0)");
  EXPECT_EQ(error_of("[platform]\ninertia = [[1, 0.1, 0], [0, 1, 0], [0, 0, 1]]\n"),
            "bad.toml: platform.inertia: not symmetric");
  EXPECT_EQ(error_of("[platform]\ninertia = [[1, 0, 0], [0, 1, 0], [0, 0, -1]]\n")
                .rfind("bad.toml: platform.inertia: not positive definite", 0),
            0u);
  EXPECT_EQ(error_of("[platform]\ninertia = [[1, 0, 0], [0, 1, 0], [0, 0, 3]]\n"),
            "bad.toml: platform.inertia: principal moments violate I1 + I2 >= I3 (no real body has "
            "them)");
  EXPECT_EQ(error_of("[payload]\nmass = 2\n")
                .rfind("bad.toml: payload.inertia: not positive definite", 0),
            0u);
  EXPECT_EQ(error_of("[drive_1]\ngear_efficiency = 1.2\n"),
            "bad.toml: drive_1.gear_efficiency: must be at most 1");
  EXPECT_EQ(error_of("[geometry]\nl3 = -0.18\n"),
            "bad.toml: geometry.l3: must be positive (got -0.18)");
  EXPECT_EQ(error_of("[encoder]\ncounts_per_turn = 0\n"),
            "bad.toml: encoder.counts_per_turn: must be a positive integer (got 0)");
}

TEST(ParamsToml, GeometryIsFixedAtTheDerivationOfTheBodies) {
  // The model takes the mass properties from the bodies: a changed length would change nothing.
  EXPECT_EQ(
      error_of("[geometry]\ndensity = 7800\n"),
      "bad.toml: geometry.density: 7800.0 differs from the mechanism's 2700.0: [geometry] is fixed "
      "(the "
      "derivation of the compiled-in bodies); give the bodies' mass, com and inertia instead");
  EXPECT_EQ(error_of("[geometry]\nl1 = 0.07\n")
                .rfind("bad.toml: geometry.l1: 0.07 differs from the mechanism's 0.05", 0),
            0u);
  // The compiled-in values, as config/default.toml writes them, are accepted.
  EXPECT_TRUE(
      identical(parse_parameters("[geometry]\nl1 = 0.05\nl3 = 0.18\ndensity = 2700\n", "ok.toml"),
                default_parameters<double>()));
}

TEST(ParamsToml, ControlBytesAreRefusedBeforeParsingWhereverTheyAre) {
  EXPECT_EQ(error_of("supply_voltage = 24.0 # \x01\n"),
            "bad.toml: byte 25 (line 1) is the control character 0x01 (not TOML text: TOML allows "
            "only tab and "
            "line ends)");
  EXPECT_EQ(error_of("[motor]\n\"a\x1f\" = 1\n")
                .rfind("bad.toml: byte 11 (line 2) is the control character 0x1F", 0),
            0u);
  EXPECT_EQ(error_of("supply_voltage = \"24\x7f\"\n")
                .rfind("bad.toml: byte 21 (line 1) is the control character 0x7F", 0),
            0u);
  EXPECT_EQ(error_of("supply_voltage = 24.0\r\r\n")
                .rfind("bad.toml: byte 22 (line 1) is the control character 0x0D", 0),
            0u);  // a carriage return only as part of a line end
  EXPECT_EQ(
      error_of(std::string("[geo\0metry]\n", 12)).rfind("bad.toml: byte 5 (line 1) is NUL", 0), 0u);
  // Tab and both line ends are TOML's own.
  EXPECT_TRUE(identical(
      parse_parameters("supply_voltage = 24.0\t# tab\r\ncurrent_limit = 15.0\n", "ok.toml"),
      default_parameters<double>()));
}

}  // namespace
}  // namespace hip::model
