// tests/canopen/test_drive_config.cpp: the configuration table (what is written, in which order)
// and the configurator's write / read-back / compare loop against a scripted SDO server,
// including a read-back that differs, a server abort and a drive of another identity, each named
// in the failure; a drive that does not answer in time is asked again (a late answer of the first
// request does not fail the next object), and one that stays silent fails as timed out.
#include <gtest/gtest.h>

#include <algorithm>
#include <deque>
#include <set>

#include "firmware/canopen/drive_config.hpp"
#include "tests/canopen/recording_bus.hpp"

namespace hip::canopen {
namespace {

using test::frame;

bool has(const ConfigTable& t, ObjectAddress a, std::uint32_t v) {
  return std::any_of(t.steps.begin(), t.steps.begin() + static_cast<std::ptrdiff_t>(t.count),
                     [&](const ConfigStep& s) { return s.object == a && s.value == v; });
}

TEST(CanopenDriveConfig, TableCarriesModeCycleHeartbeatsAndPdos) {
  const ConfigTable t = build_drive_config(DriveConfigParams{}, 2);
  ASSERT_FALSE(t.overflow);
  EXPECT_TRUE(has(t, od::kModesOfOperation, 10));
  EXPECT_TRUE(has(t, od::kInterpolationPeriodValue, 1));
  EXPECT_TRUE(has(t, od::kInterpolationPeriodIndex, 0xFD));  // -3
  EXPECT_TRUE(has(t, od::kProducerHeartbeat, 10));
  EXPECT_TRUE(has(t, {0x1016, 1}, 0x007F000F));  // the controller (7F) at 15 ms
  // A lost controller: the quick stop command (6007 = 3), then hold in quick stop active (605A =
  // 6).
  EXPECT_TRUE(has(t, od::kQuickStopOption, 6));
  EXPECT_TRUE(has(t, od::kAbortConnectionOption, 3));
  EXPECT_TRUE(has(t, od::kMotorRatedTorque, 151000));
  EXPECT_TRUE(has(t, od::kEncoderPulses, 1024));
  // The brushed RE 40 with the MR encoder: motor type, sensors, motor data, current gains.
  EXPECT_TRUE(has(t, od::kMotorType, kMotorTypeBrushedDc));
  EXPECT_TRUE(has(t, od::kSensorsConfiguration, 0x00000001));
  EXPECT_TRUE(has(t, od::kAxisConfigurationMisc, 0));
  EXPECT_TRUE(has(t, od::kEncoderType, 1));
  EXPECT_TRUE(has(t, od::kNominalCurrent, 5000));
  EXPECT_TRUE(has(t, od::kOutputCurrentLimit, 15000));
  EXPECT_TRUE(has(t, od::kThermalTimeConstant, 428));
  EXPECT_TRUE(has(t, od::kTorqueConstant, 30200));
  EXPECT_TRUE(has(t, od::kMotorResistance, 299));
  EXPECT_TRUE(has(t, od::kMotorInductance, 80));
  // PI with its zero on the winding's pole, 2 kHz: Kp = L wc, Ki = R wc (current_loop_gains.hpp).
  EXPECT_TRUE(has(t, od::kCurrentPGain, 1005310));
  EXPECT_TRUE(has(t, od::kCurrentIGain, 3757345));
  // RPDO1: disabled, remapped to 6071, type 1, re-enabled on 0x202.
  EXPECT_TRUE(has(t, {0x1400, 1}, 0x80000202));
  EXPECT_TRUE(has(t, {0x1600, 1}, 0x60710010));
  EXPECT_TRUE(has(t, {0x1400, 2}, 1));
  EXPECT_TRUE(has(t, {0x1400, 1}, 0x00000202));
  // RPDO2 event-driven controlword; RPDO3/4 stay disabled.
  EXPECT_TRUE(has(t, {0x1601, 1}, 0x60400010));
  EXPECT_TRUE(has(t, {0x1401, 2}, 255));
  EXPECT_TRUE(has(t, {0x1402, 1}, 0x80000402));
  EXPECT_FALSE(has(t, {0x1402, 1}, 0x00000402));
  // TPDO1 position on SYNC, TPDO2 statusword on change + event timer.
  EXPECT_TRUE(has(t, {0x1A00, 1}, 0x60640020));
  EXPECT_TRUE(has(t, {0x1800, 2}, 1));
  EXPECT_TRUE(has(t, {0x1800, 1}, 0x40000182));
  EXPECT_TRUE(has(t, {0x1A01, 1}, 0x60410010));
  EXPECT_TRUE(has(t, {0x1801, 2}, 255));
  EXPECT_TRUE(has(t, {0x1801, 3}, 10));
  EXPECT_TRUE(has(t, {0x1801, 5}, 100));
  EXPECT_TRUE(has(t, {0x1803, 1}, 0xC0000482));
  // Mapping is written only while the PDO is disabled: the disable comes first.
  std::size_t disable = 0, map = 0, enable = 0;
  for (std::size_t i = 0; i < t.count; ++i) {
    if (t.steps[i].object == ObjectAddress{0x1800, 1} && t.steps[i].value == 0xC0000182)
      disable = i;
    if (t.steps[i].object == ObjectAddress{0x1A00, 1}) map = i;
    if (t.steps[i].object == ObjectAddress{0x1800, 1} && t.steps[i].value == 0x40000182) enable = i;
  }
  EXPECT_LT(disable, map);
  EXPECT_LT(map, enable);
}

TEST(CanopenDriveConfig, IdentityIsCheckedFirstAndNeverWritten) {
  const ConfigTable t = build_drive_config(DriveConfigParams{}, 1);
  ASSERT_GE(t.count, 4u);
  EXPECT_EQ(t.steps[0].object, od::kDeviceType);
  EXPECT_EQ(t.steps[0].value, 0x00020192u);
  EXPECT_EQ(t.steps[1].object, od::kVendorId);
  EXPECT_EQ(t.steps[1].value, 0x000000FBu);
  EXPECT_EQ(t.steps[2].object, od::kProductCode);
  for (std::size_t i = 0; i < t.count; ++i) EXPECT_EQ(t.steps[i].check_only, i < 3) << i;
  // The motor type comes before the motor data it qualifies.
  EXPECT_EQ(t.steps[3].object, od::kMotorType);
}

// Answers downloads with 0x60 and uploads with the stored value (or a corrupted one), one answer
// a millisecond. The requests numbered in `silent` (0-based, the client's aborts not counted) get
// no answer in time: dropped, or, with `answer_late`, answered after the next request came in, as
// a stalled server catching up answers both.
struct ScriptedServer {
  test::RecordingBus bus;
  std::uint32_t corrupt_at_upload = 0xFFFFFFFF;
  std::uint32_t abort_at_download = 0xFFFFFFFF;
  std::uint32_t uploads = 0, downloads = 0, requests = 0;
  std::uint32_t last_value = 0;
  std::set<std::uint32_t> silent;
  bool answer_late = false;
  std::deque<hal::CanFrame> outbox, late;

  hal::CanFrame respond(const hal::CanFrame& req) {
    const std::uint8_t cmd = req.data[0];
    hal::CanFrame r = frame(0x581, {0, req.data[1], req.data[2], req.data[3], 0, 0, 0, 0});
    if ((cmd & 0xE0) == 0x20) {
      if (downloads++ == abort_at_download) {
        r.data[0] = 0x80;
        r.data[4] = 0x30;
        r.data[5] = 0x00;
        r.data[6] = 0x09;
        r.data[7] = 0x06;  // 0x06090030
      } else {
        r.data[0] = 0x60;
        last_value =
            req.data[4] | req.data[5] << 8 | req.data[6] << 16 | std::uint32_t{req.data[7]} << 24;
        size = 4 - ((cmd >> 2) & 3);
      }
    } else {
      const std::uint16_t index = static_cast<std::uint16_t>(req.data[1] | req.data[2] << 8);
      std::uint32_t stored = last_value;
      if (index == 0x1000) stored = device_type;
      if (index == 0x1018) stored = req.data[3] == 1 ? vendor_id : product_code;
      if (index == 0x1000 || index == 0x1018) size = 4;
      const std::uint32_t v = uploads++ == corrupt_at_upload ? stored + 1 : stored;
      r.data[0] = static_cast<std::uint8_t>(0x43 | ((4 - size) << 2));
      for (int i = 0; i < 4; ++i) r.data[4 + i] = static_cast<std::uint8_t>(v >> (8 * i));
    }
    return r;
  }
  void answer(SdoClient& c, hal::Nanos now) {
    for (const hal::CanFrame& req : bus.sent) {
      if (req.data[0] == 0x80) continue;  // the client's abort after a timeout: no answer
      const bool quiet = silent.count(requests++) != 0;
      const hal::CanFrame r = respond(req);
      while (!late.empty() && !quiet) {
        outbox.push_back(late.front());
        late.pop_front();
      }
      if (!quiet)
        outbox.push_back(r);
      else if (answer_late)
        late.push_back(r);
    }
    bus.sent.clear();
    if (outbox.empty()) return;
    c.process(outbox.front(), now);
    outbox.pop_front();
  }
  // The configurator against this server, 1 ms a turn, until it is done or failed (at most 5 s).
  void run(DriveConfigurator& cfg, const ConfigTable& t) {
    SdoClient c(bus, 1);
    cfg.start(t, c, 0);
    hal::Nanos now = 1;
    for (int k = 0; k < 5000 && cfg.status() == DriveConfigurator::Status::kRunning; ++k) {
      now += 1'000'000;
      answer(c, now);
      c.poll(now);
      cfg.advance(c, now);
    }
    elapsed = now;
  }
  hal::Nanos elapsed = 0;
  std::uint32_t size = 4;
  std::uint32_t device_type = kDeviceTypeCia402Servo;
  std::uint32_t vendor_id = kMaxonVendorId;
  std::uint32_t product_code = kEpos4ProductCode;
};

TEST(CanopenDriveConfig, WritesAndReadsBackEveryStep) {
  const ConfigTable t = build_drive_config(DriveConfigParams{}, 1);
  ScriptedServer s;
  DriveConfigurator cfg;
  s.run(cfg, t);
  EXPECT_EQ(cfg.status(), DriveConfigurator::Status::kDone);
  EXPECT_EQ(cfg.steps_done(), t.count);
  EXPECT_EQ(s.downloads, t.count - 3);  // the three identity objects are only read
  EXPECT_EQ(s.uploads, t.count);
}

TEST(CanopenDriveConfig, ReadBackMismatchFailsNamingTheObject) {
  const ConfigTable t = build_drive_config(DriveConfigParams{}, 1);
  ScriptedServer s;
  s.corrupt_at_upload = 6;  // after 1000, 1018:01/02 and 6402, 3000:01, 3000:04: 3010:01
  DriveConfigurator cfg;
  s.run(cfg, t);
  ASSERT_EQ(cfg.status(), DriveConfigurator::Status::kFailed);
  const ConfigFailure& f = cfg.failure();
  EXPECT_EQ(f.step, 6u);
  EXPECT_EQ(f.object, od::kEncoderPulses);
  EXPECT_FALSE(f.identity);
  EXPECT_TRUE(f.verifying);
  EXPECT_EQ(f.expected, 1024u);
  EXPECT_EQ(f.read, 1025u);
  EXPECT_EQ(f.what(), "read-back differs from the written value");
}

TEST(CanopenDriveConfig, ServerAbortFailsWithItsName) {
  const ConfigTable t = build_drive_config(DriveConfigParams{}, 1);
  ScriptedServer s;
  s.abort_at_download = 0;
  DriveConfigurator cfg;
  s.run(cfg, t);
  ASSERT_EQ(cfg.status(), DriveConfigurator::Status::kFailed);
  EXPECT_EQ(cfg.failure().object, od::kMotorType);  // the first write
  EXPECT_FALSE(cfg.failure().verifying);
  EXPECT_EQ(cfg.failure().abort, SdoAbort::kRange);
  EXPECT_EQ(cfg.failure().what(), "value range of parameter exceeded");
}

TEST(CanopenDriveConfig, AnotherProductIsRefusedBeforeAnyWrite) {
  const ConfigTable t = build_drive_config(DriveConfigParams{}, 1);
  ScriptedServer s;
  s.product_code = 0x63500000;  // some other maxon product
  DriveConfigurator cfg;
  s.run(cfg, t);
  ASSERT_EQ(cfg.status(), DriveConfigurator::Status::kFailed);
  const ConfigFailure& f = cfg.failure();
  EXPECT_TRUE(f.identity);
  EXPECT_EQ(f.object, od::kProductCode);
  EXPECT_EQ(f.expected, kEpos4ProductCode);
  EXPECT_EQ(f.read, 0x63500000u);
  EXPECT_EQ(s.downloads, 0u);
  EXPECT_EQ(f.what(), "drive identity differs from the configured one (not the expected drive)");
}

// A drive silent for two requests in one step (a stall of 100 ms): asked again each time, the
// configuration completes, every step written and read back once plus the two repeats.
TEST(CanopenDriveConfig, ATimedOutRequestIsSentAgain) {
  const ConfigTable t = build_drive_config(DriveConfigParams{}, 1);
  ScriptedServer s;
  s.silent = {7, 8};  // the 8th request and its first repeat
  DriveConfigurator cfg;
  s.run(cfg, t);
  EXPECT_EQ(cfg.status(), DriveConfigurator::Status::kDone) << cfg.failure().what();
  EXPECT_EQ(cfg.steps_done(), t.count);
  EXPECT_EQ(cfg.timeouts_retried(), 2u);
  EXPECT_EQ(s.requests, (t.count - 3) + t.count + 2);
}

// A stalled drive that answers the timed-out request late, after its repeat came in: the client
// takes the first answer for the repeat's (the same request) and drops the second, which arrives
// during the next transfer, as the previous transfer's late duplicate; without that it would
// abort the next object as a protocol error.
TEST(CanopenDriveConfig, ALateAnswerToATimedOutRequestDoesNotFailTheNextObject) {
  const ConfigTable t = build_drive_config(DriveConfigParams{}, 1);
  for (std::uint32_t at : {3u, 4u, 9u}) {  // a write, its read-back, a later write
    ScriptedServer s;
    s.silent = {at};
    s.answer_late = true;
    DriveConfigurator cfg;
    s.run(cfg, t);
    EXPECT_EQ(cfg.status(), DriveConfigurator::Status::kDone) << at << ": " << cfg.failure().what();
    EXPECT_EQ(cfg.steps_done(), t.count) << at;
    EXPECT_EQ(cfg.timeouts_retried(), 1u) << at;
  }
}

// A drive that stays silent: one request and kTimeoutRetries repeats, 50 ms each, then the
// configuration fails naming the timeout and the object.
TEST(CanopenDriveConfig, ADriveThatStaysSilentFailsAsTimedOut) {
  const ConfigTable t = build_drive_config(DriveConfigParams{}, 1);
  ScriptedServer s;
  for (std::uint32_t k = 5; k < 5 + 1 + DriveConfigurator::kTimeoutRetries; ++k) s.silent.insert(k);
  DriveConfigurator cfg;
  s.run(cfg, t);
  ASSERT_EQ(cfg.status(), DriveConfigurator::Status::kFailed);
  EXPECT_EQ(cfg.failure().sdo, SdoError::kTimeout);
  EXPECT_EQ(cfg.failure().what(), "timed out");
  EXPECT_EQ(cfg.timeouts_retried(), DriveConfigurator::kTimeoutRetries);
  EXPECT_EQ(s.requests, 5u + 1u + DriveConfigurator::kTimeoutRetries);
  EXPECT_GE(s.elapsed, (1 + DriveConfigurator::kTimeoutRetries) * SdoClient::kDefaultTimeout);
}

}  // namespace
}  // namespace hip::canopen
