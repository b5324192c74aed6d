// tests/epos/test_sdo_server.cpp: the emulator's SDO server: expedited and segmented transfers
// both ways, every abort path (CiA 301 7.2.4.3.17) and malformed frames.
#include <string>

#include "tests/epos/drive_harness.hpp"

namespace hip::sim::epos::test {
namespace {

namespace od = canopen::od;

struct AbortCase {
  const char* name;
  std::vector<std::uint8_t> request;
  SdoAbort expected;
};

class EposSdoAbort : public ::testing::TestWithParam<AbortCase> {};

TEST_P(EposSdoAbort, AnswersWithTheRightCode) {
  Harness h;
  const AbortCase& c = GetParam();
  const Payload p = h.sdo(c.request);
  ASSERT_EQ(p[0], canopen::sdo::kAbort) << c.name;
  EXPECT_EQ(abort_code(p), static_cast<std::uint32_t>(c.expected))
      << c.name << ": got 0x" << std::hex << abort_code(p);
  // The multiplexer of the request is echoed.
  if (c.request[0] != 0x00 && c.request[0] != 0x60 && c.request[0] != 0x70) {
    EXPECT_EQ(p[1], c.request[1]);
    EXPECT_EQ(p[2], c.request[2]);
    EXPECT_EQ(p[3], c.request[3]);
  }
}

INSTANTIATE_TEST_SUITE_P(
    AllPaths, EposSdoAbort,
    ::testing::Values(
        AbortCase{"upload no object (1006 absent)",
                  {0x40, 0x06, 0x10, 0, 0, 0, 0, 0},
                  SdoAbort::kNoObject},
        AbortCase{"download no object", {0x2B, 0x34, 0x12, 0, 1, 0, 0, 0}, SdoAbort::kNoObject},
        AbortCase{"upload no subindex", {0x40, 0x01, 0x30, 9, 0, 0, 0, 0}, SdoAbort::kNoSubindex},
        AbortCase{"download no subindex (1800:04 reserved)",
                  {0x2F, 0x00, 0x18, 4, 1, 0, 0, 0},
                  SdoAbort::kNoSubindex},
        AbortCase{"write read-only 6041", {0x2B, 0x41, 0x60, 0, 1, 0, 0, 0}, SdoAbort::kReadOnly},
        AbortCase{"write const 1005", {0x23, 0x05, 0x10, 0, 0x80, 0, 0, 0}, SdoAbort::kReadOnly},
        AbortCase{"segmented write read-only 1018:01",
                  {0x21, 0x18, 0x10, 1, 4, 0, 0, 0},
                  SdoAbort::kReadOnly},
        AbortCase{"too long: 4 bytes into U16 6040",
                  {0x23, 0x40, 0x60, 0, 6, 0, 0, 0},
                  SdoAbort::kTooLong},
        AbortCase{"too short: 1 byte into U16 6040",
                  {0x2F, 0x40, 0x60, 0, 6, 0, 0, 0},
                  SdoAbort::kTooShort},
        AbortCase{"too long: 2 bytes into U8 6060",
                  {0x2B, 0x60, 0x60, 0, 10, 0, 0, 0},
                  SdoAbort::kTooLong},
        AbortCase{"segmented size too long", {0x21, 0x40, 0x60, 0, 4, 0, 0, 0}, SdoAbort::kTooLong},
        AbortCase{
            "segmented size too short", {0x21, 0x65, 0x60, 0, 2, 0, 0, 0}, SdoAbort::kTooShort},
        AbortCase{"too high: 3001:01 above 5000 mA",
                  {0x23, 0x01, 0x30, 1, 0x89, 0x13, 0, 0},
                  SdoAbort::kTooHigh},
        AbortCase{"too high: 6007 = 4", {0x2B, 0x07, 0x60, 0, 4, 0, 0, 0}, SdoAbort::kTooHigh},
        AbortCase{"too low: 2000 node id 0", {0x2F, 0x00, 0x20, 0, 0, 0, 0, 0}, SdoAbort::kTooLow},
        AbortCase{"too low: 605A = -1", {0x2B, 0x5A, 0x60, 0, 0xFF, 0xFF, 0, 0}, SdoAbort::kTooLow},
        AbortCase{"range: 6060 mode 7", {0x2F, 0x60, 0x60, 0, 7, 0, 0, 0}, SdoAbort::kRange},
        AbortCase{
            "range: 2001 bit rate code 5", {0x2F, 0x01, 0x20, 0, 5, 0, 0, 0}, SdoAbort::kRange},
        AbortCase{
            "range: 1003:00 written non-zero", {0x2F, 0x03, 0x10, 0, 1, 0, 0, 0}, SdoAbort::kRange},
        AbortCase{"range: TPDO transmission type 250",
                  {0x2F, 0x00, 0x18, 2, 250, 0, 0, 0},
                  SdoAbort::kRange},
        AbortCase{"range: valid RPDO1 gets another COB-ID",
                  {0x23, 0x00, 0x14, 1, 0x02, 0x03, 0, 0},
                  SdoAbort::kRange},
        AbortCase{"range: 29-bit PDO COB-ID",
                  {0x23, 0x00, 0x14, 1, 0x01, 0x02, 0, 0xA0},
                  SdoAbort::kRange},
        AbortCase{"mapping entries change only with sub 0 = 0",
                  {0x23, 0x00, 0x16, 1, 0x10, 0, 0x40, 0x60},
                  SdoAbort::kUnsupportedAccess},
        AbortCase{"block download not supported",
                  {0xC2, 0x00, 0x10, 0, 0, 0, 0, 0},
                  SdoAbort::kBadCommand},
        AbortCase{
            "block upload not supported", {0xA0, 0x00, 0x10, 0, 0, 0, 0, 0}, SdoAbort::kBadCommand},
        AbortCase{"ccs 7 undefined", {0xE0, 0x00, 0x10, 0, 0, 0, 0, 0}, SdoAbort::kBadCommand},
        AbortCase{"download segment without a transfer",
                  {0x00, 1, 2, 3, 4, 5, 6, 7},
                  SdoAbort::kBadCommand},
        AbortCase{"upload segment without a transfer",
                  {0x60, 0, 0, 0, 0, 0, 0, 0},
                  SdoAbort::kBadCommand}),
    [](const ::testing::TestParamInfo<AbortCase>& info) {
      std::string n;
      for (const char* c = info.param.name; *c; ++c)
        n += std::isalnum(static_cast<unsigned char>(*c)) ? *c : '_';
      return n;
    });

TEST(EposSdo, ExpeditedDownloadAndUploadRoundTrip) {
  Harness h;
  EXPECT_EQ(h.write(od::kFollowingErrorWindow, 12345, 4), 0u);
  EXPECT_EQ(h.read(od::kFollowingErrorWindow), 12345u);
  EXPECT_EQ(h.write(od::kTargetTorque, -250, 2), 0u);
  EXPECT_EQ(h.drive.od().get(od::kTargetTorque), -250);  // sign-extended I16
  // Upload response command byte gives the size: 0x4B for a U16, 0x4F for a U8, 0x43 for U32.
  EXPECT_EQ(h.sdo({0x40, 0x41, 0x60, 0, 0, 0, 0, 0})[0], 0x4B);
  EXPECT_EQ(h.sdo({0x40, 0x01, 0x10, 0, 0, 0, 0, 0})[0], 0x4F);
  EXPECT_EQ(h.sdo({0x40, 0x00, 0x10, 0, 0, 0, 0, 0})[0], 0x43);
  // Expedited without size indication (0x22) takes the object's size.
  EXPECT_EQ(h.sdo({0x22, 0x17, 0x10, 0, 100, 0, 0, 0})[0], 0x60);
  EXPECT_EQ(h.read(od::kProducerHeartbeat), 100u);
}

TEST(EposSdo, DefaultsMatchTheEpos4) {
  Harness h(5);
  EXPECT_EQ(h.read(0x1000, 0), 0x00020192u);
  EXPECT_EQ(h.read(od::kCobIdSync), 0x80u);
  EXPECT_EQ(h.read(od::kCobIdEmcy), 0x85u);
  EXPECT_EQ(h.read(0x1400, 1), 0x205u);
  EXPECT_EQ(h.read(0x1403, 1), 0x505u);
  EXPECT_EQ(h.read(0x1400, 2), 255u);
  EXPECT_EQ(h.read(0x1800, 1), 0x40000185u);
  EXPECT_EQ(h.read(0x1801, 1), 0xC0000285u);
  EXPECT_EQ(h.read(0x1803, 1), 0xC0000485u);
  EXPECT_EQ(h.read(0x1800, 3), 10u);
  EXPECT_EQ(h.read(0x1602, 2), canopen::pdo_map_entry(od::kTargetPosition, 32));
  EXPECT_EQ(h.read(0x1A03, 2), canopen::pdo_map_entry(od::kVelocityActual, 32));
  EXPECT_EQ(h.read(od::kNodeId), 5u);
  EXPECT_EQ(h.read(od::kNominalCurrent), 5000u);
  EXPECT_EQ(h.read(od::kOutputCurrentLimit), 15000u);
  EXPECT_EQ(h.read(od::kEncoderPulses), 500u);
  EXPECT_EQ(h.read(od::kQuickStopOption), 6u);
  EXPECT_EQ(h.read(od::kShutdownOption), 0u);
  EXPECT_EQ(h.read(od::kDisableOperationOption), 1u);
  EXPECT_EQ(h.read(od::kFaultReactionOption), 2u);
  EXPECT_EQ(h.read(od::kAbortConnectionOption), 3u);
  EXPECT_EQ(h.read(od::kModesOfOperation), 1u);
  EXPECT_EQ(h.read(od::kFollowingErrorWindow), 2000u);
  EXPECT_EQ(h.read(od::kMaxMotorSpeed), 50000u);
  EXPECT_EQ(h.read(od::kQuickStopDeceleration), 10000u);
  EXPECT_EQ(h.read(od::kInterpolationPeriodValue), 0u);
  EXPECT_EQ(h.read(od::kInterpolationPeriodIndex), 0xFDu);  // I8 -3 in one byte
  EXPECT_EQ(h.read(od::kMotorType), 10u);
  EXPECT_EQ(h.read(0x3003, 3), 100000u);
}

// The EPOS4 subset has no write-only object, so the server's write-only path is exercised on a
// table of its own (the same engine the drive uses).
struct NoRules final : SdoWriteHook {
  SdoAbort validate_write(const Entry&, std::int64_t) override { return SdoAbort::kNone; }
  void after_write(const Entry&, std::int64_t v) override { last = v; }
  std::int64_t last = 0;
};

TEST(EposSdo, WriteOnlyObjectRefusesUpload) {
  Entry wo;
  wo.index = 0x2100;
  wo.object_name = wo.name = "write-only command";
  wo.type = DataType::kU16;
  wo.access = Access::kWo;
  wo.min = 0;
  wo.max = 0xFFFF;
  const std::array<Entry, 1> table{wo};
  ObjectDictionary dict(1, table);
  NoRules rules;
  SdoServer server(dict, rules);
  const auto up =
      server.on_request(std::array<std::uint8_t, 8>{0x40, 0x00, 0x21, 0, 0, 0, 0, 0}, 0);
  ASSERT_TRUE(up.has_value());
  EXPECT_EQ(abort_code(*up), static_cast<std::uint32_t>(SdoAbort::kWriteOnly));
  const auto down =
      server.on_request(std::array<std::uint8_t, 8>{0x2B, 0x00, 0x21, 0, 0x34, 0x12, 0, 0}, 0);
  ASSERT_TRUE(down.has_value());
  EXPECT_EQ((*down)[0], 0x60);
  EXPECT_EQ(rules.last, 0x1234);
  for (const Entry& e : epos4_entries()) EXPECT_NE(e.access, Access::kWo) << std::hex << e.index;
}

TEST(EposSdo, SegmentedUploadOfTheSoftwareVersion) {
  Harness h;
  const Payload init = h.sdo({0x40, 0x0A, 0x10, 0, 0, 0, 0, 0});
  ASSERT_EQ(init[0], 0x41);
  const std::uint32_t size = init[4] | (init[5] << 8);
  std::string text;
  bool toggle = false;
  for (int guard = 0; guard < 20; ++guard) {
    const Payload seg =
        h.sdo({static_cast<std::uint8_t>(0x60 | (toggle ? 0x10 : 0)), 0, 0, 0, 0, 0, 0, 0});
    ASSERT_NE(seg[0], canopen::sdo::kAbort);
    EXPECT_EQ(bool(seg[0] & 0x10), toggle);
    const int n = 7 - ((seg[0] >> 1) & 7);
    for (int i = 0; i < n; ++i) text += static_cast<char>(seg[static_cast<std::size_t>(1 + i)]);
    toggle = !toggle;
    if (seg[0] & 1) break;
  }
  EXPECT_EQ(text.size(), size);
  EXPECT_EQ(text, "hipjoint EPOS4 emulator, firmware 0x0150");
  // A short string (5 bytes) also goes segmented, in one last segment.
  EXPECT_EQ(h.sdo({0x40, 0x08, 0x10, 0, 0, 0, 0, 0})[0], 0x41);
  const Payload seg = h.sdo({0x60, 0, 0, 0, 0, 0, 0, 0});
  EXPECT_EQ(seg[0], 0x00 | (2 << 1) | 1);
  EXPECT_EQ(std::string(seg.begin() + 1, seg.begin() + 6), "EPOS4");
}

TEST(EposSdo, UploadToggleErrorAborts) {
  Harness h;
  ASSERT_EQ(h.sdo({0x40, 0x0A, 0x10, 0, 0, 0, 0, 0})[0], 0x41);
  ASSERT_EQ(h.sdo({0x60, 0, 0, 0, 0, 0, 0, 0})[0] & 0x10, 0);
  const Payload p = h.sdo({0x60, 0, 0, 0, 0, 0, 0, 0});  // toggle should be 1
  EXPECT_EQ(abort_code(p), static_cast<std::uint32_t>(SdoAbort::kToggleNotAlternated));
  EXPECT_EQ(p[1], 0x0A);
  EXPECT_EQ(p[2], 0x10);
  EXPECT_FALSE(h.drive.sdo().busy());
}

TEST(EposSdo, SegmentedDownload) {
  Harness h;
  // 0x21: size indicated (4) for 6065; one segment with 4 bytes (n = 3), last.
  EXPECT_EQ(h.sdo({0x21, 0x65, 0x60, 0, 4, 0, 0, 0})[0], 0x60);
  const Payload r =
      h.sdo({static_cast<std::uint8_t>(0x00 | (3 << 1) | 1), 0x10, 0x27, 0, 0, 0, 0, 0});
  EXPECT_EQ(r[0], 0x20);
  EXPECT_EQ(h.read(od::kFollowingErrorWindow), 10000u);
  // Without size indication (0x20), two segments: 3 + 1 bytes; the second toggles.
  EXPECT_EQ(h.sdo({0x20, 0x65, 0x60, 0, 0, 0, 0, 0})[0], 0x60);
  EXPECT_EQ(h.sdo({static_cast<std::uint8_t>(0x00 | (4 << 1)), 0x20, 0x4E, 0x00, 0, 0, 0, 0})[0],
            0x20);
  EXPECT_EQ(h.sdo({static_cast<std::uint8_t>(0x10 | (6 << 1) | 1), 0x00, 0, 0, 0, 0, 0, 0})[0],
            0x30);
  EXPECT_EQ(h.read(od::kFollowingErrorWindow), 20000u);
}

TEST(EposSdo, SegmentedDownloadErrors) {
  Harness h;
  // Toggle error.
  ASSERT_EQ(h.sdo({0x21, 0x65, 0x60, 0, 4, 0, 0, 0})[0], 0x60);
  EXPECT_EQ(abort_code(h.sdo({0x10 | (3 << 1) | 1, 1, 2, 3, 4, 0, 0, 0})),
            static_cast<std::uint32_t>(SdoAbort::kToggleNotAlternated));
  // More data than indicated.
  ASSERT_EQ(h.sdo({0x21, 0x65, 0x60, 0, 4, 0, 0, 0})[0], 0x60);
  EXPECT_EQ(abort_code(h.sdo({0x00, 1, 2, 3, 4, 5, 6, 7})),
            static_cast<std::uint32_t>(SdoAbort::kTooLong));
  // Truncated: last segment ends before the indicated size.
  ASSERT_EQ(h.sdo({0x21, 0x65, 0x60, 0, 4, 0, 0, 0})[0], 0x60);
  EXPECT_EQ(abort_code(h.sdo({0x00 | (5 << 1) | 1, 1, 2, 0, 0, 0, 0, 0})),
            static_cast<std::uint32_t>(SdoAbort::kTooShort));
  // Size not indicated, too much data for a U32.
  ASSERT_EQ(h.sdo({0x20, 0x65, 0x60, 0, 0, 0, 0, 0})[0], 0x60);
  EXPECT_EQ(abort_code(h.sdo({0x00 | (2 << 1) | 1, 1, 2, 3, 4, 5, 0, 0})),
            static_cast<std::uint32_t>(SdoAbort::kTooLong));
  // Range is checked on the assembled value.
  ASSERT_EQ(h.sdo({0x21, 0x07, 0x60, 0, 2, 0, 0, 0})[0], 0x60);
  EXPECT_EQ(abort_code(h.sdo({0x00 | (5 << 1) | 1, 9, 0, 0, 0, 0, 0, 0})),
            static_cast<std::uint32_t>(SdoAbort::kTooHigh));
  EXPECT_EQ(h.read(od::kAbortConnectionOption), 3u);
}

TEST(EposSdo, IdleSegmentedTransferTimesOut) {
  Harness h;
  ASSERT_EQ(h.sdo({0x21, 0x65, 0x60, 0, 4, 0, 0, 0})[0], 0x60);
  h.take();
  h.run_ms(1100);
  const auto r = h.take_id(canopen::cob::kSdoTx + 1);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].data[0], 0x80);
  EXPECT_EQ(r[0].data[4] | (r[0].data[5] << 8) | (r[0].data[6] << 16) | (r[0].data[7] << 24),
            static_cast<int>(SdoAbort::kTimeout));
}

TEST(EposSdo, ClientAbortEndsTheTransferSilently) {
  Harness h;
  ASSERT_EQ(h.sdo({0x40, 0x0A, 0x10, 0, 0, 0, 0, 0})[0], 0x41);
  EXPECT_FALSE(h.sdo_raw({0x80, 0x0A, 0x10, 0, 0, 0, 0x04, 0x05}).has_value());
  EXPECT_FALSE(h.drive.sdo().busy());
}

TEST(EposSdo, MalformedFramesAreIgnoredAndCounted) {
  Harness h;
  for (std::uint8_t len = 0; len < 8; ++len) {
    std::vector<std::uint8_t> b(len, 0x40);
    EXPECT_FALSE(h.sdo_raw(b).has_value()) << "DLC " << int(len);
  }
  hal::CanFrame rtr = make_frame(0x601, {0x40, 0x00, 0x10, 0, 0, 0, 0, 0});
  rtr.rtr = true;
  h.take();
  h.send(rtr);
  EXPECT_TRUE(h.take_id(0x581).empty());
  EXPECT_EQ(h.drive.sdo().ignored_frames(), 8u);
  // Frames for another node are not ours.
  EXPECT_FALSE(h.sdo_raw({}).has_value());
  h.send(0x602, {0x40, 0x00, 0x10, 0, 0, 0, 0, 0});
  EXPECT_TRUE(h.take().empty());
  // The server still works.
  EXPECT_EQ(h.read(0x1000, 0), 0x00020192u);
}

TEST(EposSdo, NoSdoInNmtStopped) {
  Harness h;
  h.nmt(canopen::NmtCommand::kStop);
  EXPECT_FALSE(h.sdo_raw({0x40, 0x00, 0x10, 0, 0, 0, 0, 0}).has_value());
  h.nmt(canopen::NmtCommand::kEnterPreOperational);
  EXPECT_TRUE(h.sdo_raw({0x40, 0x00, 0x10, 0, 0, 0, 0, 0}).has_value());
}

TEST(EposSdo, MotorDataOnlyWithThePowerStageOff) {
  Harness h;
  h.controlword(0x06);
  h.controlword(0x0F);
  ASSERT_EQ(h.drive.state(), canopen::cia402::State::kOperationEnabled);
  EXPECT_EQ(h.write(od::kOutputCurrentLimit, 3000, 4),
            static_cast<std::uint32_t>(SdoAbort::kDeviceState));
  EXPECT_EQ(h.write(od::kEncoderPulses, 1024, 4),
            static_cast<std::uint32_t>(SdoAbort::kDeviceState));
  h.controlword(0x00);
  EXPECT_EQ(h.write(od::kOutputCurrentLimit, 3000, 4), 0u);
}

TEST(EposSdo, RatedTorqueFollowsNominalCurrentAndTorqueConstant) {
  Harness h;
  ASSERT_EQ(h.write(od::kNominalCurrent, 4000, 4), 0u);
  ASSERT_EQ(h.write(od::kTorqueConstant, 30200, 4), 0u);             // uNm/A
  EXPECT_EQ(h.read(od::kMotorRatedTorque), 4000u * 30200u / 1000u);  // uNm
}

TEST(EposSdo, ConsumerHeartbeatRejectsTwoEntriesForOneNode) {
  Harness h;
  ASSERT_EQ(h.write(0x1016, 1, canopen::consumer_heartbeat_entry(10, 100), 4), 0u);
  EXPECT_EQ(h.write(0x1016, 2, canopen::consumer_heartbeat_entry(10, 150), 4),
            static_cast<std::uint32_t>(SdoAbort::kParameterIncompatible));
  EXPECT_EQ(h.write(0x1016, 2, canopen::consumer_heartbeat_entry(11, 150), 4), 0u);
}

}  // namespace
}  // namespace hip::sim::epos::test
