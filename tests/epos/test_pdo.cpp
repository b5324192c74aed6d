// tests/epos/test_pdo.cpp: PDO mapping rules (pre-operational only, mappable objects, 64-bit
// limit), RPDO length errors (EMCY 0x8210 / 0x8220), transmission types 1 (SYNC, values latched
// at SYNC, RPDO applied at the next SYNC) and 255 (event-driven with inhibit time), and PDOs only
// in NMT operational.
#include "tests/epos/drive_harness.hpp"

namespace hip::sim::epos::test {
namespace {

namespace od = canopen::od;
using canopen::pdo_map_entry;
using State = canopen::cia402::State;

constexpr std::uint32_t kAbortDeviceState = static_cast<std::uint32_t>(SdoAbort::kDeviceState);
constexpr std::uint32_t kAbortNotMappable = static_cast<std::uint32_t>(SdoAbort::kNotMappable);
constexpr std::uint32_t kAbortPdoLength = static_cast<std::uint32_t>(SdoAbort::kPdoLength);

// The mapping the project's master uses: RPDO1 {6040, 6071}, TPDO1 {6041, 6064, 6077}, type 1.
void map_cyclic_cst(Harness& h) {
  ASSERT_EQ(h.write(0x1600, 0, 0, 1), 0u);
  ASSERT_EQ(h.write(0x1600, 1, pdo_map_entry(od::kControlword, 16), 4), 0u);
  ASSERT_EQ(h.write(0x1600, 2, pdo_map_entry(od::kTargetTorque, 16), 4), 0u);
  ASSERT_EQ(h.write(0x1600, 0, 2, 1), 0u);
  ASSERT_EQ(h.write(0x1400, 2, 1, 1), 0u);
  ASSERT_EQ(h.write(0x1A00, 0, 0, 1), 0u);
  ASSERT_EQ(h.write(0x1A00, 1, pdo_map_entry(od::kStatusword, 16), 4), 0u);
  ASSERT_EQ(h.write(0x1A00, 2, pdo_map_entry(od::kPositionActual, 32), 4), 0u);
  ASSERT_EQ(h.write(0x1A00, 3, pdo_map_entry(od::kTorqueActual, 16), 4), 0u);
  ASSERT_EQ(h.write(0x1A00, 0, 3, 1), 0u);
  ASSERT_EQ(h.write(0x1800, 2, 1, 1), 0u);
}

std::uint16_t u16(const hal::CanFrame& f, int at) {
  return static_cast<std::uint16_t>(f.data[static_cast<std::size_t>(at)] |
                                    (f.data[static_cast<std::size_t>(at + 1)] << 8));
}
std::int32_t i32(const hal::CanFrame& f, int at) {
  std::uint32_t u = 0;
  for (int i = 0; i < 4; ++i)
    u |= std::uint32_t{f.data[static_cast<std::size_t>(at + i)]} << (8 * i);
  return static_cast<std::int32_t>(u);
}

TEST(EposPdo, MappingOnlyInPreOperational) {
  Harness h;
  h.nmt(canopen::NmtCommand::kStart);
  EXPECT_EQ(h.write(0x1600, 0, 0, 1), kAbortDeviceState);
  EXPECT_EQ(h.write(0x1A00, 0, 0, 1), kAbortDeviceState);
  h.nmt(canopen::NmtCommand::kStop);
  h.nmt(canopen::NmtCommand::kEnterPreOperational);
  EXPECT_EQ(h.write(0x1600, 0, 0, 1), 0u);
}

TEST(EposPdo, MappingValidation) {
  Harness h;
  ASSERT_EQ(h.write(0x1600, 0, 0, 1), 0u);
  ASSERT_EQ(h.write(0x1A00, 0, 0, 1), 0u);
  // Not mappable: 6065 (no PDO flag), a read-only object into an RPDO, a wrong length, a
  // non-existent object, a dummy entry.
  EXPECT_EQ(h.write(0x1600, 1, pdo_map_entry(od::kFollowingErrorWindow, 32), 4), kAbortNotMappable);
  EXPECT_EQ(h.write(0x1600, 1, pdo_map_entry(od::kStatusword, 16), 4), kAbortNotMappable);
  EXPECT_EQ(h.write(0x1600, 1, pdo_map_entry(od::kControlword, 32), 4), kAbortNotMappable);
  EXPECT_EQ(h.write(0x1600, 1, pdo_map_entry({0x6099, 0}, 32), 4), kAbortNotMappable);
  EXPECT_EQ(h.write(0x1600, 1, pdo_map_entry({0x0006, 0}, 16), 4), kAbortNotMappable);
  // A writable object in a TPDO is fine (read direction), a read-only one too.
  EXPECT_EQ(h.write(0x1A00, 1, pdo_map_entry(od::kTargetTorque, 16), 4), 0u);
  // Length: 3 x 32 bit = 96 > 64 bit.
  ASSERT_EQ(h.write(0x1A00, 1, pdo_map_entry(od::kPositionActual, 32), 4), 0u);
  ASSERT_EQ(h.write(0x1A00, 2, pdo_map_entry(od::kVelocityActual, 32), 4), 0u);
  ASSERT_EQ(h.write(0x1A00, 3, pdo_map_entry(od::kFollowingErrorActual, 32), 4), 0u);
  EXPECT_EQ(h.write(0x1A00, 0, 3, 1), kAbortPdoLength);
  EXPECT_EQ(h.write(0x1A00, 0, 2, 1), 0u);
  // Count beyond the entries written (an empty entry) and beyond 8.
  ASSERT_EQ(h.write(0x1600, 0, 0, 1), 0u);
  ASSERT_EQ(h.write(0x1600, 1, 0, 4), 0u);  // an empty entry may be written
  EXPECT_EQ(h.write(0x1600, 0, 1, 1), kAbortNotMappable);
  EXPECT_EQ(h.write(0x1600, 0, 9, 1), static_cast<std::uint32_t>(SdoAbort::kTooHigh));
}

TEST(EposPdo, NoPdosOutsideOperational) {
  Harness h;
  map_cyclic_cst(h);
  h.take();
  h.sync();
  h.run_ms(5);
  EXPECT_TRUE(h.take_id(0x181).empty());
  h.send(0x201, {0x06, 0x00, 0x00, 0x00});
  h.sync();
  h.step();
  EXPECT_EQ(h.drive.od().get(od::kControlword), 0);  // RPDO ignored in pre-operational
}

// Mapped as the master maps it, operational, the motor at 1 rad, one step taken, the output
// drained.
void start_cyclic(Harness& h) {
  map_cyclic_cst(h);
  h.nmt(canopen::NmtCommand::kStart);
  h.motor.set_state(1.0, 0.0);
  h.step();
  h.take();
}

TEST(EposPdo, SynchronousTpdoLatchedAtSyncAndRpdoAppliedAtNextSync) {
  Harness h;
  start_cyclic(h);
  h.sync();
  auto t = h.take_id(0x181);
  ASSERT_EQ(t.size(), 1u);
  EXPECT_EQ(t[0].len, 8);
  EXPECT_EQ(u16(t[0], 0), 0x0240);  // switch on disabled, remote
  const std::int32_t counts = h.motor.feedback().encoder_counts;
  EXPECT_EQ(i32(t[0], 2), counts);
  // RPDO {6040 = shutdown, 6071 = 0}: not applied until the next SYNC.
  h.send(0x201, {0x06, 0x00, 0x00, 0x00});
  h.step(5);
  EXPECT_EQ(h.drive.state(), State::kSwitchOnDisabled);
  h.take();
  h.sync();
  t = h.take_id(0x181);
  ASSERT_EQ(t.size(), 1u);
  EXPECT_EQ(u16(t[0], 0) & 0x6F, 0x40);  // TPDO encoded before the RPDO was applied
  h.step();
  EXPECT_EQ(h.drive.state(), State::kReadyToSwitchOn);
  h.sync();
  t = h.take_id(0x181);
  EXPECT_EQ(u16(t[0], 0), 0x0221);
}

// sense() between steps: the TPDO at the SYNC carries the encoder at that instant (what the runners
// give it at the SYNC's arrival), not the reading of the last step.
TEST(EposPdo, SenseAtTheSyncIsWhatTheTpdoCarries) {
  Harness h;
  start_cyclic(h);
  MotorFeedback fb = h.motor.feedback();
  const std::int32_t at_step = fb.encoder_counts;
  fb.encoder_counts = at_step + 37;  // the motor moved 37 counts since that step
  h.drive.sense(fb);
  h.sync();
  auto t = h.take_id(0x181);
  ASSERT_EQ(t.size(), 1u);
  EXPECT_EQ(i32(t[0], 2), at_step + 37);
  // The next step reads the same counter: no jump counted twice.
  h.motor.set_state(1.0 + 37.0 * 2.0 * 3.14159265358979 / h.drive.encoder_counts_per_turn(), 0.0);
  h.step();
  h.take();
  h.sync();
  t = h.take_id(0x181);
  ASSERT_EQ(t.size(), 1u);
  EXPECT_NEAR(i32(t[0], 2), at_step + 37, 1);
}

TEST(EposPdo, EventDrivenTpdoHonoursInhibitTime) {
  Harness h;
  h.nmt(canopen::NmtCommand::kStart);
  h.step();
  auto t = h.take_id(0x181);  // TPDO1 {6041}, type 255, inhibit 1 ms: sent on entry
  ASSERT_EQ(t.size(), 1u);
  EXPECT_EQ(t[0].len, 2);
  h.run_ms(5);
  EXPECT_TRUE(h.take_id(0x181).empty());  // unchanged: nothing
  h.controlword(0x06);
  h.controlword(0x07);  // two changes 100 us apart: the second waits for the inhibit time
  t = h.take_id(0x181);
  ASSERT_EQ(t.size(), 1u);
  EXPECT_EQ(u16(t[0], 0), 0x0221);
  h.run_ms(1);
  t = h.take_id(0x181);
  ASSERT_EQ(t.size(), 1u);
  EXPECT_EQ(u16(t[0], 0), 0x0223);
  EXPECT_GE(t[0].timestamp, 1'000'000);
}

TEST(EposPdo, EventDrivenRpdoAppliesAtOnce) {
  Harness h;
  h.nmt(canopen::NmtCommand::kStart);
  h.send(0x201, {0x06, 0x00});  // RPDO1 {6040}, type 255
  EXPECT_EQ(h.drive.state(), State::kReadyToSwitchOn);
}

TEST(EposPdo, RpdoLengthErrorsRaiseEmcy) {
  Harness h;
  map_cyclic_cst(h);
  h.nmt(canopen::NmtCommand::kStart);
  h.take();
  h.send(0x201, {0x06, 0x00, 0x10});  // 3 of 4 bytes: discarded, EMCY 0x8210
  auto e = h.take_id(0x81);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(u16(e[0], 0), 0x8210);
  EXPECT_EQ(e[0].data[2] & 0x11, 0x11);  // generic + communication
  h.sync();
  h.step();
  EXPECT_EQ(h.drive.od().get(od::kControlword), 0);
  EXPECT_TRUE(h.drive.statusword() & canopen::cia402::sw::kWarning);
  h.take();
  h.send(0x201, {0x06, 0x00, 0x10, 0x00, 0xAA});  // 5 bytes: used, EMCY 0x8220
  e = h.take_id(0x81);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(u16(e[0], 0), 0x8220);
  h.sync();
  h.step();
  EXPECT_EQ(h.drive.od().get(od::kControlword), 6);
  EXPECT_EQ(h.drive.od().get(od::kTargetTorque), 16);
  // Fault reset acknowledges the communication errors: EMCY 0000 with register 0.
  h.take();
  h.send(0x201, {0x86, 0x00, 0x00, 0x00});
  h.sync();
  h.step();
  e = h.take_id(0x81);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(u16(e[0], 0), 0x0000);
  EXPECT_EQ(e[0].data[2], 0);
}

TEST(EposPdo, CobIdChangesNeedTheInvalidBitFirst) {
  Harness h;
  EXPECT_EQ(h.write(0x1400, 1, 0x80000201, 4), 0u);
  EXPECT_EQ(h.write(0x1400, 1, 0x00000211, 4), 0u);
  h.nmt(canopen::NmtCommand::kStart);
  h.send(0x201, {0x06, 0x00});
  EXPECT_EQ(h.drive.state(), State::kSwitchOnDisabled);
  h.send(0x211, {0x06, 0x00});
  EXPECT_EQ(h.drive.state(), State::kReadyToSwitchOn);
  // An invalid TPDO (TPDO2 default) is never sent; making it valid sends it.
  h.take();
  h.run_ms(3);
  EXPECT_TRUE(h.take_id(0x281).empty());
}

TEST(EposPdo, EveryNthSync) {
  Harness h;
  ASSERT_EQ(h.write(0x1800, 2, 3, 1), 0u);
  h.nmt(canopen::NmtCommand::kStart);
  int sent = 0;
  for (int i = 0; i < 9; ++i) {
    h.take();
    h.sync();
    sent += static_cast<int>(h.take_id(0x181).size());
    h.step(10);
  }
  EXPECT_EQ(sent, 3);
}

}  // namespace
}  // namespace hip::sim::epos::test

namespace hip::sim::epos::test {
namespace {

TEST(EposPdo, ModeByRpdoSwitchesOnlyToAModeTheDriveRuns) {
  Harness h;
  h.nmt(canopen::NmtCommand::kStart);
  h.send(0x301, {0x00, 0x00, 0x0A});  // RPDO2 {6040, 6060 = CST}
  EXPECT_EQ(h.drive.od().get(canopen::od::kModesOfOperationDisplay), 10);
  h.send(0x301, {0x00, 0x00, 0x07});  // not a mode of this drive: not taken
  h.step();
  EXPECT_EQ(h.drive.od().get(canopen::od::kModesOfOperationDisplay), 10);
}

}  // namespace
}  // namespace hip::sim::epos::test
