// tests/model/test_param_record.cpp: the binary parameter record (firmware/model/param_record.hpp)
// round-trips every field bit-exactly, and each refusal (truncation, magic, version, length, CRC,
// a value out of range, a body that is not physical) is the one decode_record reports; the TOML
// loader and the record share one check (parameter_checks.hpp) and name the same key.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

#include "firmware/model/crc32.hpp"
#include "firmware/model/default_parameters.hpp"
#include "firmware/model/param_record.hpp"
#include "firmware/model/params_toml.hpp"

namespace hip::model {
namespace {

RecordResult decode(const RecordBytes& b, Parameters<double>& out) { return decode_record(b, out); }

void put_u16(RecordBytes& b, std::size_t at, std::uint16_t v) {
  b[at] = static_cast<std::uint8_t>(v);
  b[at + 1] = static_cast<std::uint8_t>(v >> 8);
}

TEST(Crc32, MatchesTheIeeeCheckValue) {
  const char* s = "123456789";
  const auto* p = reinterpret_cast<const std::uint8_t*>(s);
  EXPECT_EQ(crc32(std::span<const std::uint8_t>(p, 9)), 0xCBF43926u);
  EXPECT_EQ(
      crc32(std::span<const std::uint8_t>(p + 4, 5), crc32(std::span<const std::uint8_t>(p, 4))),
      0xCBF43926u);
}

TEST(ParamRecord, VisitsEveryDoubleOnceAndHasItsFixedSize) {
  Parameters<double> p = default_parameters<double>();
  std::size_t n = 0;
  visit_record_fields(p, [&n](double&) { ++n; });
  EXPECT_EQ(n, kRecordDoubles);
  EXPECT_EQ(kRecordBytes, 1272u);
  // Every byte of the double part is some field: setting all visited fields to distinct values
  // changes each 8-byte word of the payload (the gains are stored only when given).
  p.gains.given = true;
  double v = 1.0;
  visit_record_fields(p, [&v](double& x) { x = (v += 1.0); });
  const RecordBytes b = encode_record(p);
  for (std::size_t k = 0; k < kRecordDoubles; ++k) {
    double d = 0;
    std::memcpy(&d, b.data() + kRecordHeaderBytes + 8 * k, 8);  // little-endian host
    EXPECT_EQ(d, 2.0 + static_cast<double>(k)) << k;
  }
}

TEST(ParamRecord, RoundTripsEveryFieldBitExactly) {
  for (const Parameters<double>& p :
       {default_parameters<double>(), leg_payload_parameters<double>()}) {
    const RecordBytes b = encode_record(p);
    Parameters<double> back{};
    const RecordResult r = decode(b, back);
    ASSERT_TRUE(r.ok()) << record_status_name(r.status);
    EXPECT_TRUE(identical(p, back));
    EXPECT_EQ(to_toml(p), to_toml(back));
  }
}

TEST(ParamRecord, CarriesTheBrakeAndRefusesUnknownFlags) {
  Parameters<double> p = leg_payload_parameters<double>();
  p.brake.fitted = true;
  p.brake.holding_torque = 0.55;
  RecordBytes b = encode_record(p);
  Parameters<double> back{};
  ASSERT_TRUE(decode(b, back).ok());
  EXPECT_TRUE(back.brake.fitted);
  EXPECT_EQ(back.brake.holding_torque, 0.55);
  // Flags are the payload's last word: bit 4 means nothing in this version, so it is refused
  // (with the CRC made to match, so that it is the value check that refuses it).
  b[kRecordBytes - 4] |= 0x10;
  const std::uint32_t crc =
      crc32(std::span<const std::uint8_t>(b.data() + kRecordHeaderBytes, kRecordPayloadBytes));
  for (int i = 0; i < 4; ++i) b[12 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
  EXPECT_EQ(decode(b, back).status, RecordStatus::kValue);
}

// The encoder kind decides the controller's start-up mode (app::offsets_known_at_power_up): bit 3
// of the flags, clear for the paper's incremental encoders, so a version 2 record written before
// the bit existed decodes as incremental.
TEST(ParamRecord, CarriesTheEncoderKind) {
  Parameters<double> p = default_parameters<double>();
  Parameters<double> back{};
  RecordBytes b = encode_record(p);
  EXPECT_EQ(b[kRecordBytes - 4] & 0x08, 0);
  ASSERT_TRUE(decode(b, back).ok());
  EXPECT_FALSE(back.encoder.absolute);
  p.encoder.absolute = true;
  b = encode_record(p);
  EXPECT_EQ(b[kRecordBytes - 4] & 0x08, 0x08);
  ASSERT_TRUE(decode(b, back).ok());
  EXPECT_TRUE(back.encoder.absolute);
  EXPECT_EQ(to_toml(p), to_toml(back));
}

TEST(ParamRecord, HeaderIsLittleEndianWithMagicVersionLengthAndCrc) {
  const RecordBytes b = encode_record(default_parameters<double>());
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(b.data()), 4), "HIPP");
  EXPECT_EQ(b[4] | b[5] << 8, kRecordVersion);
  EXPECT_EQ(b[6] | b[7] << 8, static_cast<int>(kRecordHeaderBytes));
  EXPECT_EQ(b[8] | b[9] << 8 | b[10] << 16 | b[11] << 24, static_cast<int>(kRecordPayloadBytes));
  const std::uint32_t crc = std::uint32_t{b[12]} | std::uint32_t{b[13]} << 8 |
                            std::uint32_t{b[14]} << 16 | std::uint32_t{b[15]} << 24;
  EXPECT_EQ(crc, crc32(std::span<const std::uint8_t>(b.data() + kRecordHeaderBytes,
                                                     kRecordPayloadBytes)));
}

TEST(ParamRecord, RefusesEachBrokenLayoutAndLeavesTheOutputAlone) {
  const Parameters<double> p = leg_payload_parameters<double>();
  const RecordBytes good = encode_record(p);
  const Parameters<double> untouched = default_parameters<double>();
  auto expect = [&](const RecordBytes& b, std::size_t len, RecordStatus want) {
    Parameters<double> out = untouched;
    const RecordResult r = decode_record(std::span<const std::uint8_t>(b).first(len), out);
    EXPECT_EQ(r.status, want) << record_status_name(r.status);
    EXPECT_TRUE(identical(out, untouched));
    return r;
  };
  expect(good, kRecordHeaderBytes - 1, RecordStatus::kTooShort);
  expect(good, kRecordBytes - 1, RecordStatus::kTooShort);
  RecordBytes b = good;
  b[0] ^= 1;
  expect(b, b.size(), RecordStatus::kBadMagic);
  b = good;
  put_u16(b, 4, kRecordVersion + 1);
  EXPECT_EQ(expect(b, b.size(), RecordStatus::kVersion).version, kRecordVersion + 1);
  b = good;
  put_u16(b, 6, kRecordHeaderBytes + 4);
  expect(b, b.size(), RecordStatus::kLength);
  b = good;
  b[8] = static_cast<std::uint8_t>(b[8] - 8);  // one double fewer
  expect(b, b.size(), RecordStatus::kLength);
  for (std::size_t at : {kRecordHeaderBytes, kRecordHeaderBytes + 500, kRecordBytes - 1}) {
    b = good;
    b[at] ^= 0x10;
    expect(b, b.size(), RecordStatus::kCrc);
  }
  b = good;
  b[12] ^= 0x01;  // the CRC field itself
  expect(b, b.size(), RecordStatus::kCrc);
}

// A record whose CRC is right but whose values are not: what a host that skips the checks would
// send. Each is refused with the key and problem the TOML loader names for the same file.
TEST(ParamRecord, RefusesValuesTheTomlLoaderRefusesWithTheSameKey) {
  struct Case {
    const char* toml;
    void (*bad)(Parameters<double>&);
    const char* key;
    ParamProblem problem;
  };
  const Case cases[] = {
      {"[distal_2]\nmass = 0\n", [](Parameters<double>& p) { p.distal[1].mass = 0; },
       "distal_2.mass", ParamProblem::kNotPositive},
      {"[geometry]\nl3 = -0.18\n", [](Parameters<double>& p) { p.geometry.l3 = -0.18; },
       "geometry.l3", ParamProblem::kNotPositive},
      {"[drive_1]\ngear_efficiency = 1.2\n",
       [](Parameters<double>& p) { p.drive[0].gear_efficiency = 1.2; }, "drive_1.gear_efficiency",
       ParamProblem::kAboveOne},
      {"[platform]\ninertia = [[1e-3, 1e-4, 0], [0, 1e-3, 0], [0, 0, 1e-3]]\n",
       [](Parameters<double>& p) { p.platform.inertia(0, 1) = 1e-4; }, "platform.inertia",
       ParamProblem::kNotSymmetric},
      {"[platform]\ninertia = [[1e-3, 0, 0], [0, 1e-3, 0], [0, 0, 3e-3]]\n",
       [](Parameters<double>& p) {
         p.platform.inertia = Vec3<double>(1e-3, 1e-3, 3e-3).asDiagonal();
       },
       "platform.inertia", ParamProblem::kTriangleInequality},
      {"[payload]\nmass = 2\n", [](Parameters<double>& p) { p.payload.mass = 2; },
       "payload.inertia", ParamProblem::kNotPositiveDefinite},
      {"[encoder]\ncounts_per_turn = 0\n",
       [](Parameters<double>& p) { p.encoder.counts_per_turn = 0; }, "encoder.counts_per_turn",
       ParamProblem::kCountsOutOfRange},
      {"[motor]\nno_load_current = -1\n",
       [](Parameters<double>& p) { p.motor.no_load_current = -1; }, "motor.no_load_current",
       ParamProblem::kNegative},
  };
  for (const Case& c : cases) {
    std::string toml_error;
    try {
      (void)parse_parameters(c.toml, "bad.toml");
    } catch (const std::runtime_error& e) {
      toml_error = e.what();
    }
    EXPECT_EQ(
        toml_error.rfind(
            std::string("bad.toml: ") + c.key + ": " + std::string(problem_text(c.problem)), 0),
        0u)
        << toml_error;
    Parameters<double> p = default_parameters<double>();
    c.bad(p);
    Parameters<double> out{};
    const RecordResult r = decode_record(encode_record(p), out);
    EXPECT_EQ(r.status, RecordStatus::kValue) << c.key;
    EXPECT_EQ(r.check.key_view(), c.key);
    EXPECT_EQ(r.check.problem, c.problem) << c.key;
  }
}

// Numbers TOML cannot spell but a binary record can carry.
TEST(ParamRecord, RefusesNonFiniteNumbersEverywhere) {
  Parameters<double> p = default_parameters<double>();
  p.proximal[2].com(1) = std::numeric_limits<double>::quiet_NaN();
  Parameters<double> out{};
  RecordResult r = decode_record(encode_record(p), out);
  EXPECT_EQ(r.status, RecordStatus::kValue);
  EXPECT_EQ(r.check.key_view(), "proximal_3.com");
  EXPECT_EQ(r.check.problem, ParamProblem::kNotFinite);
  p = default_parameters<double>();
  p.gravity(2) = std::numeric_limits<double>::infinity();
  r = decode_record(encode_record(p), out);
  EXPECT_EQ(r.check.key_view(), "gravity");
  EXPECT_EQ(r.check.problem, ParamProblem::kNotFinite);
}

TEST(ParamChecks, TheCompiledInParameterSetsPass) {
  EXPECT_TRUE(check_parameters(default_parameters<double>()).ok());
  EXPECT_TRUE(check_parameters(leg_payload_parameters<double>()).ok());
}

}  // namespace
}  // namespace hip::model
