// tests/epos/test_commissioning_objects.cpp: the emulated EPOS4's commissioning objects with their
// effect on the motor seam: 6402 motor type and 3000:01 sensors against the fitted motor, 3000:04
// axis polarity, the wiring mistakes of drive_wiring.hpp (reversed motor, reversed encoder, wrong
// counts per turn, wrong rated torque) as a CST torque step shows them in 6064 and 30D1, and
// 1010 / 1011 store / restore through the parameter store file (round trip, "load", a wrong
// signature, a corrupt file refused with its line).
#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/epos/drive_harness.hpp"

namespace hip::sim::epos::test {
namespace {

namespace od = canopen::od;
using State = canopen::cia402::State;

// The RE 40 configuration the master writes: DC motor, encoder 1 only, 1024 pulses, kt 30.2 mNm/A.
void configure_re40(Harness& h) {
  ASSERT_EQ(h.write(od::kMotorType, canopen::kMotorTypeBrushedDc, 2), 0u);
  ASSERT_EQ(h.write(od::kSensorsConfiguration, canopen::kSensorDigitalEncoder1, 4), 0u);
  ASSERT_EQ(h.write(od::kEncoderPulses, 1024, 4), 0u);
  ASSERT_EQ(h.write(od::kNominalCurrent, 5000, 4), 0u);
  ASSERT_EQ(h.write(od::kTorqueConstant, 30200, 4), 0u);
  ASSERT_EQ(h.write(od::kMotorRatedTorque, 151000, 4), 0u);
}

void enable_cst(Harness& h) {
  ASSERT_EQ(h.write(od::kModesOfOperation, 10, 1), 0u);
  h.controlword(0x06);
  h.controlword(0x0F);
}

struct Step {
  std::int32_t counts = 0;      // 6064 after the step
  std::int32_t current_mA = 0;  // 30D1:01 during it
};

// +50 per mille (7.55 mNm) for 20 ms from rest.
Step torque_step(Harness& h) {
  const auto before = static_cast<std::int32_t>(*h.read(od::kPositionActual));
  EXPECT_EQ(h.write(od::kTargetTorque, 50, 2), 0u);
  h.run_ms(20);
  Step s;
  s.current_mA = static_cast<std::int32_t>(*h.read(od::kCurrentActualAveraged));
  s.counts = static_cast<std::int32_t>(*h.read(od::kPositionActual)) - before;
  EXPECT_EQ(h.write(od::kTargetTorque, 0, 2), 0u);
  return s;
}

Step run_wired(const DriveWiring& w) {
  DriveConfig cfg;
  cfg.wiring = w;
  Harness h(1, cfg);
  configure_re40(h);
  enable_cst(h);
  EXPECT_EQ(h.drive.state(), State::kOperationEnabled);
  return torque_step(h);
}

// The correctly wired drive: 7.55 mNm on the bare rotor (142 g cm^2) for 20 ms turns it
// 0.5 tau t^2 / J = 0.106 rad = 69 counts of 4096, at 250 mA (7.55 mNm / 30.2 mNm/A).
TEST(EposCommissioning, CorrectWiringMovesForwardAtTheCommandedCurrent) {
  const Step s = run_wired({});
  EXPECT_NEAR(s.current_mA, 250, 2);
  EXPECT_NEAR(s.counts, 69, 3);
}

TEST(EposCommissioning, ReversedMotorTurnsBackwardsAtTheSameCurrent) {
  const Step s = run_wired({.motor_reversed = true});
  EXPECT_NEAR(s.current_mA, 250, 2);  // the drive measures the current it drives
  EXPECT_NEAR(s.counts, -69, 3);
}

TEST(EposCommissioning, ReversedEncoderCountsBackwards) {
  const Step s = run_wired({.encoder_reversed = true});
  EXPECT_NEAR(s.current_mA, 250, 2);
  EXPECT_NEAR(s.counts, -69, 3);
}

TEST(EposCommissioning, WrongCountsPerTurnScalesTheCounts) {
  const Step s = run_wired({.encoder_counts_per_turn = 2000});  // a 500-line encoder fitted
  EXPECT_NEAR(s.current_mA, 250, 2);
  EXPECT_NEAR(s.counts, 69.0 * 2000.0 / 4096.0, 3);
}

TEST(EposCommissioning, WrongRatedTorqueDrawsAnotherCurrent) {
  const Step s = run_wired({.rated_torque_factor = 2.0});
  EXPECT_NEAR(s.current_mA, 500, 3);
  EXPECT_NEAR(s.counts, 138, 5);
}

TEST(EposCommissioning, AxisPolarityTurnsTorqueAndCountsTogether) {
  Harness h;
  configure_re40(h);
  ASSERT_EQ(h.write(od::kAxisConfigurationMisc, canopen::kAxisPolarityInverted, 4), 0u);
  enable_cst(h);
  const double angle0 = h.motor.angle_rad();
  const Step s = torque_step(h);
  EXPECT_NEAR(s.current_mA, 250, 2);
  EXPECT_NEAR(s.counts, 69, 3);            // positive in the axis's own sense...
  EXPECT_LT(h.motor.angle_rad(), angle0);  // ...which is the motor's negative one
}

TEST(EposCommissioning, BrushlessMotorTypeOnAFittedDcMotorFaultsOnEnable) {
  DriveConfig cfg;
  cfg.wiring.motor_type = canopen::kMotorTypeBrushedDc;
  Harness h(1, cfg);
  EXPECT_EQ(*h.read(od::kMotorType), canopen::kMotorTypeSinusoidalBldc);  // the EPOS4's default
  h.nmt(canopen::NmtCommand::kStart);
  h.take();
  enable_cst(h);
  h.step(2);
  EXPECT_EQ(h.drive.state(), State::kFault);
  EXPECT_EQ(*h.read(od::kErrorCode), 0x6320u);
  bool emcy = false;
  for (const auto& f : h.take_id(canopen::cob::kEmcy + 1))
    emcy |= f.data[0] == 0x20 && f.data[1] == 0x63;
  EXPECT_TRUE(emcy);
  // Hall sensors configured for the DC motor: the same error.
  Harness hall(1, cfg);
  ASSERT_EQ(hall.write(od::kMotorType, canopen::kMotorTypeBrushedDc, 2), 0u);
  enable_cst(hall);
  hall.step(2);
  EXPECT_EQ(hall.drive.state(), State::kFault);
  // Configured as the master does: enables and drives the motor.
  Harness ok(1, cfg);
  configure_re40(ok);
  enable_cst(ok);
  ok.step(2);
  EXPECT_EQ(ok.drive.state(), State::kOperationEnabled);
  EXPECT_NEAR(torque_step(ok).counts, 69, 3);
}

TEST(EposCommissioning, SensorConfigurationWithoutEncoder1LeavesThePositionStill) {
  Harness h;
  configure_re40(h);
  ASSERT_EQ(h.write(od::kSensorsConfiguration, 0, 4), 0u);
  enable_cst(h);
  EXPECT_EQ(torque_step(h).counts, 0);
}

std::string temp_path(const char* name) {
  return std::string(::testing::TempDir()) + "/" + name + "_" + std::to_string(::getpid());
}

std::string slurp(const std::string& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(EposCommissioning, StoreRestoreRoundTripThroughTheFile) {
  const std::string file = temp_path("store_round_trip");
  std::remove(file.c_str());
  {
    ParameterStore store(file);
    ASSERT_EQ(store.load(), "");
    Harness h;
    h.drive.use_store(store);
    ASSERT_EQ(h.write(od::kMotorType, 1, 2), 0u);
    ASSERT_EQ(h.write(od::kFollowingErrorWindow, 777, 4), 0u);
    ASSERT_EQ(h.write({0x1017, 0}, 25, 2), 0u);
    EXPECT_EQ(*h.read(od::kStoreParameters), 1u);
    EXPECT_EQ(h.write(od::kStoreParameters, 0x12345678, 4), 0x08000020u);  // not "save"
    ASSERT_EQ(h.write(od::kStoreParameters, canopen::kSaveSignature, 4), 0u);
    EXPECT_EQ(*h.read(od::kStoreParameters), 1u);
  }
  const std::string text = slurp(file);
  EXPECT_EQ(text.rfind("epos-sim parameter store 1\n", 0), 0u) << text;
  EXPECT_NE(text.find("node 1 0x6402:00 1\n"), std::string::npos);
  EXPECT_EQ(text.find("0x6040:00"), std::string::npos);  // commands are not parameters
  {
    // A new process (a power cycle): the stored values come back, also after NMT resets.
    ParameterStore store(file);
    ASSERT_EQ(store.load(), "");
    Harness h;
    h.drive.use_store(store);
    h.drive.power_on(h.now);
    EXPECT_EQ(*h.read(od::kMotorType), 1u);
    EXPECT_EQ(*h.read(od::kFollowingErrorWindow), 777u);
    EXPECT_EQ(*h.read(0x1017, 0), 25u);
    h.nmt(canopen::NmtCommand::kResetCommunication);
    EXPECT_EQ(*h.read(0x1017, 0), 25u);
    // "load": the factory values at the next reset, and the file no longer holds the node.
    EXPECT_EQ(h.write(od::kRestoreDefaults, canopen::kSaveSignature, 4), 0x08000020u);
    ASSERT_EQ(h.write(od::kRestoreDefaults, canopen::kLoadSignature, 4), 0u);
    EXPECT_EQ(*h.read(od::kMotorType), 1u);  // until the reset
    h.nmt(canopen::NmtCommand::kResetNode);
    EXPECT_EQ(*h.read(od::kMotorType), canopen::kMotorTypeSinusoidalBldc);
    EXPECT_EQ(*h.read(od::kFollowingErrorWindow), 2000u);
  }
  EXPECT_EQ(slurp(file).find("node 1 "), std::string::npos);
  std::remove(file.c_str());
}

TEST(EposCommissioning, CorruptStoreFileIsRefusedNamingTheProblem) {
  const std::string file = temp_path("store_corrupt");
  {
    ParameterStore store(file);
    ASSERT_EQ(store.load(), "");
    ASSERT_TRUE(store.save(2, {{od::kFollowingErrorWindow, 1234}, {od::kMotorType, 1}}));
  }
  const std::string good = slurp(file);
  auto write = [&](const std::string& text) {
    std::ofstream(file, std::ios::trunc) << text;
    ParameterStore s(file);
    return s.load();
  };
  EXPECT_EQ(write(good), "");
  std::string flipped = good;
  flipped[flipped.find("1234")] = '9';  // a changed digit: the CRC no longer matches
  EXPECT_NE(write(flipped).find("CRC mismatch"), std::string::npos) << write(flipped);
  EXPECT_NE(write(good.substr(0, good.size() / 2)).find("no crc32 line"), std::string::npos);
  EXPECT_NE(write("").find("no crc32 line"), std::string::npos);
  // A well-formed record of an object the drive lacks (the CRC made to match): named by line.
  std::string body = "epos-sim parameter store 1\nnode 1 0x7777:00 5\n";
  const std::string bad_object = body + fmt::format("crc32 0x{:08X}\n", crc32(body));
  const std::string e = write(bad_object);
  EXPECT_NE(e.find("line 2: object 0x7777:00 does not exist"), std::string::npos) << e;
  body = "epos-sim parameter store 1\nnode 1 0x6402:00 99\n";
  EXPECT_NE(write(body + fmt::format("crc32 0x{:08X}\n", crc32(body)))
                .find("line 2: value 99 out of range"),
            std::string::npos);
  body = "something else\n";
  EXPECT_NE(write(body + fmt::format("crc32 0x{:08X}\n", crc32(body))).find("line 1: expected"),
            std::string::npos);
  std::remove(file.c_str());
}

}  // namespace
}  // namespace hip::sim::epos::test
