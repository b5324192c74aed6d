// tests/model/test_gain_params.cpp: the rig's tuned gains as parameters: the bounds that
// model/gain_bounds.hpp derives from the mechanism (the holding gain from the gravity load), the
// [gains] table of the TOML file (all or none, one line naming a bad key), and the parameter
// record's version 2 that carries them, with a version 1 record still read (as derived gains).
#include <gtest/gtest.h>

#include <cstring>
#include <stdexcept>
#include <string>

#include "firmware/model/crc32.hpp"
#include "firmware/model/default_parameters.hpp"
#include "firmware/model/gain_bounds.hpp"
#include "firmware/model/param_record.hpp"
#include "firmware/model/params_toml.hpp"

namespace hip::model {
namespace {

// The rig's derived gains as a tuned set.
TunedGains<double> derived(const Parameters<double>& p) {
  TunedGains<double> g;
  g.given = true;
  g.axis = bandwidth_gains(p);
  return g;
}

std::string load_error(const std::string& text) {
  try {
    (void)parse_parameters(text, "rig.toml");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(GainBounds, HoldingGainFollowsTheGravityLoadAndTheDefaultsLieInside) {
  // Measured: the largest gravity torque of the 5 x 5 x 5 workspace grid over 0.05 rad.
  const GainBounds d = gain_bounds(default_parameters<double>());
  EXPECT_NEAR(d.peak_gravity[0], 0.3518, 5e-4);
  EXPECT_NEAR(d.kp_min[0], 7.036, 0.01);
  EXPECT_NEAR(d.kp_min[1], 3.681, 0.01);
  EXPECT_NEAR(d.kp_min[2], 4.432, 0.01);
  const GainBounds leg = gain_bounds(leg_payload_parameters<double>());
  EXPECT_NEAR(leg.kp_min[2], 2.373, 0.01);
  for (const Parameters<double>& p :
       {default_parameters<double>(), leg_payload_parameters<double>()}) {
    const GainBounds b = gain_bounds(p);
    const auto g = bandwidth_gains(p);
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_GT(g[i].kp, b.kp_min[i]) << i;
      EXPECT_LT(g[i].kp, b.kp_max[i]) << i;
      EXPECT_LT(g[i].ki, b.ki_max[i]) << i;
      EXPECT_LT(g[i].kd, b.kd_max[i]) << i;
    }
    Parameters<double> tuned = p;
    tuned.gains = derived(p);
    EXPECT_TRUE(check_parameters(tuned).ok());
  }
}

TEST(GainsToml, TheTableRoundTripsAndReachesTheRecord) {
  Parameters<double> p = default_parameters<double>();
  p.gains = derived(p);
  p.gains.feedforward = false;
  p.gains.axis[1].kp = 12.5;
  const std::string text = to_toml(p);
  EXPECT_NE(text.find("[gains]\nfeedforward = false\nkp = ["), std::string::npos) << text;
  const Parameters<double> back = parse_parameters(text, "rig.toml");
  EXPECT_TRUE(identical(back, p));
  Parameters<double> decoded{};
  const RecordResult r = decode_record(encode_record(p), decoded);
  ASSERT_TRUE(r.ok()) << record_status_name(r.status);
  EXPECT_EQ(r.version, 2);
  EXPECT_TRUE(identical(decoded, p));
  EXPECT_TRUE(decoded.gains.given);
  EXPECT_FALSE(decoded.gains.feedforward);
  EXPECT_EQ(decoded.gains.axis[1].kp, 12.5);
  // Without the table: not given, and no [gains] written.
  EXPECT_EQ(to_toml(default_parameters<double>()).find("[gains]"), std::string::npos);
  EXPECT_FALSE(parse_parameters("", "rig.toml").gains.given);
}

TEST(GainsToml, BadTablesGetOneLineNamingTheKey) {
  const std::string full = gains_toml(derived(default_parameters<double>()));
  EXPECT_EQ(
      load_error("[gains]\nfeedforward = true\nkp = [20, 20, 20]\n"),
      "rig.toml: gains.ki: missing (a [gains] table gives every key, an array of 3: motors 1-3)");
  EXPECT_EQ(load_error(full + "kq = 1\n"), "rig.toml: gains.kq: unknown key");
  std::string zero = full;
  zero.replace(zero.find("kp = [") + 6,
               zero.find(',', zero.find("kp = [")) - zero.find("kp = [") - 6, "0.0");
  EXPECT_EQ(load_error(zero).rfind("rig.toml: gains.kp[0]: below the holding gain 7.03", 0), 0u)
      << load_error(zero);
  EXPECT_NE(load_error(zero).find(
                "(got 0.0): the P term alone must hold its largest gravity torque within 0.05 rad"),
            std::string::npos);
  Parameters<double> p = default_parameters<double>();
  p.gains = derived(p);
  p.gains.axis[2].kd = 1e3;
  EXPECT_EQ(load_error(to_toml(p)).rfind("rig.toml: gains.kd[2]: above the gain limit", 0), 0u)
      << load_error(to_toml(p));
  p.gains = derived(p);
  p.gains.axis[1].derivative_cutoff_hz = 450;
  EXPECT_EQ(load_error(to_toml(p)),
            "rig.toml: gains.derivative_cutoff[1]: outside the derivative cutoff band 1.0..400.0 "
            "Hz (got 450.0)");
}

TEST(GainsRecord, RefusesAZeroKpWithTheKeyTheLoaderNames) {
  Parameters<double> p = leg_payload_parameters<double>();
  p.gains = derived(p);
  p.gains.axis[2].kp = 0;
  Parameters<double> out{};
  const RecordResult r = decode_record(encode_record(p), out);
  EXPECT_EQ(r.status, RecordStatus::kValue);
  EXPECT_EQ(r.check.key_view(), "gains.kp[2]");
  EXPECT_EQ(r.check.problem, ParamProblem::kBelowHoldingGain);
  EXPECT_NEAR(r.check.limit, 2.373, 0.01);
}

// A version 1 record (written before the gains existed): the same bytes without the 12 gain
// doubles. It decodes as its parameters with derived gains.
TEST(GainsRecord, AVersionOneRecordIsReadWithDerivedGains) {
  const Parameters<double> p = leg_payload_parameters<double>();
  const RecordBytes v2 = encode_record(p);
  std::vector<std::uint8_t> v1(kRecordHeaderBytes + kRecordV1PayloadBytes);
  const std::size_t doubles1 = (kRecordDoubles - kRecordGainDoubles) * 8;
  std::memcpy(v1.data(), v2.data(), kRecordHeaderBytes + doubles1);
  std::memcpy(v1.data() + kRecordHeaderBytes + doubles1,
              v2.data() + kRecordHeaderBytes + kRecordDoubles * 8, kRecordIntegerBytes);
  auto seal = [&v1](std::uint16_t version) {
    v1[4] = static_cast<std::uint8_t>(version);
    v1[5] = 0;
    const std::uint32_t len = kRecordV1PayloadBytes;
    for (int i = 0; i < 4; ++i) v1[8 + i] = static_cast<std::uint8_t>(len >> (8 * i));
    const std::uint32_t crc =
        crc32(std::span<const std::uint8_t>(v1.data() + kRecordHeaderBytes, kRecordV1PayloadBytes));
    for (int i = 0; i < 4; ++i) v1[12 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
  };
  seal(1);
  Parameters<double> out{};
  RecordResult r = decode_record(v1, out);
  ASSERT_TRUE(r.ok()) << record_status_name(r.status);
  EXPECT_EQ(r.version, 1);
  EXPECT_TRUE(identical(out, p));
  EXPECT_FALSE(out.gains.given);
  // Version 1 had no gains flag: the bit is refused there.
  v1[v1.size() - 4] |= 0x02;
  seal(1);
  EXPECT_EQ(decode_record(v1, out).status, RecordStatus::kValue);
  // A version-1-length record that says version 2, and a version 3: refused by layout.
  v1[v1.size() - 4] &= static_cast<std::uint8_t>(~0x02);
  seal(2);
  EXPECT_EQ(decode_record(v1, out).status, RecordStatus::kLength);
  seal(3);
  EXPECT_EQ(decode_record(v1, out).status, RecordStatus::kVersion);
}

TEST(GainsRecord, GainsNotInForceMustBeZero) {
  Parameters<double> p = default_parameters<double>();
  RecordBytes b = encode_record(p);
  // The first gain double (kp of motor 1) set to 1.0 with the flag clear, CRC resealed.
  const std::size_t at = kRecordHeaderBytes + (kRecordDoubles - kRecordGainDoubles) * 8;
  const double one = 1.0;
  std::memcpy(b.data() + at, &one, 8);
  const std::uint32_t crc =
      crc32(std::span<const std::uint8_t>(b.data() + kRecordHeaderBytes, kRecordPayloadBytes));
  for (int i = 0; i < 4; ++i) b[12 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
  Parameters<double> out{};
  EXPECT_EQ(decode_record(b, out).status, RecordStatus::kValue);
}

}  // namespace
}  // namespace hip::model
