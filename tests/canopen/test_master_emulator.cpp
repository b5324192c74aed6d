// tests/canopen/test_master_emulator.cpp: the master against three emulated EPOS4 drives over
// the virtual bus (1 Mbit/s bit-time model): start-up configuration with read-back, enable,
// 10,000 cycles of PDOs without a missed frame, then 1 % random frame loss where every lost
// frame is accounted for: each lost SYNC or TPDO1 shows as a missed TPDO on the master, each lost
// RPDO as one RPDO fewer received by the drive, and the sum equals what the bus dropped.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <random>

#include "hal/virtual/fault_injection.hpp"
#include "tests/canopen/lockstep_rig.hpp"

namespace hip::canopen {
namespace {

using test::LockstepRig;

TEST(CanopenMasterEmulator, StartUpConfiguresAndVerifiesEveryDrive) {
  LockstepRig rig;
  ASSERT_TRUE(rig.start_up()) << master_phase_name(rig.master().phase()) << ": "
                              << rig.master().error().name() << " step "
                              << rig.master().error().config.step << " "
                              << rig.master().error().config.what();
  for (std::size_t i = 0; i < 3; ++i) {
    const auto& od = rig.drive(i).od();
    EXPECT_EQ(od.get(od::kModesOfOperation), 10);
    EXPECT_EQ(od.get(od::kInterpolationPeriodValue), 1);
    EXPECT_EQ(od.get(od::kInterpolationPeriodIndex), -3);
    EXPECT_EQ(od.get(od::kProducerHeartbeat), 10);
    EXPECT_EQ(od.get({0x1016, 1}), (0x7F << 16) | 15);
    EXPECT_EQ(od.get(od::kQuickStopOption), 6);
    EXPECT_EQ(od.get(od::kAbortConnectionOption), 3);
    EXPECT_EQ(od.get({0x1A00, 1}), 0x60640020);
    EXPECT_EQ(od.get({0x1600, 1}), 0x60710010);
    EXPECT_EQ(rig.drive(i).nmt_state(), NmtState::kOperational);
    EXPECT_TRUE(rig.master().feedback(i).started);
    EXPECT_EQ(rig.master().feedback(i).state, cia402::State::kSwitchOnDisabled);
  }
}

TEST(CanopenMasterEmulator, TenThousandCyclesWithoutAMissedFrame) {
  LockstepRig rig;
  ASSERT_TRUE(rig.start_up());
  ASSERT_TRUE(rig.enable()) << rig.master().feedback(0).error.name();
  const std::uint64_t rpdo0 = rig.drive(0).pdo().rpdos_received();
  const std::uint64_t sent0 = rig.master().counters().rpdos_sent;
  double worst_theta_error = 0;
  for (int k = 0; k < 10'000; ++k) {
    // A gentle torque pattern so the positions move (+-20 per mille of 151 mNm).
    for (std::size_t i = 0; i < 3; ++i) {
      rig.targets()[i] = 0.151 * 0.02 * std::sin(0.002 * k + 2.0 * static_cast<double>(i));
    }
    rig.cycle();
    for (std::size_t i = 0; i < 3; ++i) {
      const DriveFeedback& fb = rig.master().feedback(i);
      ASSERT_TRUE(fb.fresh) << "drive " << i << " cycle " << k;
      ASSERT_FALSE(fb.error.code != DriveError::kNone) << fb.error.name();
      ASSERT_EQ(fb.state, cia402::State::kOperationEnabled);
      // theta was latched at this cycle's SYNC; the motor has moved on by at most |w| * 1 ms.
      const double motor = rig.motor(i).angle_rad();
      const double bound =
          2 * (2 * 3.14159265358979 / 4096) + std::abs(rig.motor(i).velocity_rad_s()) * 1.1e-3;
      worst_theta_error = std::max(worst_theta_error, std::abs(motor - fb.theta) / bound);
    }
  }
  EXPECT_LE(worst_theta_error, 1.0);
  for (std::size_t i = 0; i < 3; ++i) {
    const DriveFeedback& fb = rig.master().feedback(i);
    EXPECT_EQ(fb.tpdo_missed, 0u);
    EXPECT_EQ(fb.tpdo_late, 0u);
    EXPECT_EQ(fb.tpdo_duplicate, 0u);
    EXPECT_EQ(fb.pdo_errors, 0u);
    EXPECT_FALSE(fb.heartbeat_lost);
    EXPECT_EQ(fb.emcy_count, 0u);
  }
  EXPECT_EQ(rig.master().counters().send_failures, 0u);
  EXPECT_EQ(rig.master().counters().rpdos_sent - sent0, 30'000u);
  EXPECT_EQ(rig.drive(0).pdo().rpdos_received() - rpdo0, 10'000u);
  EXPECT_EQ(rig.bus().counters().rx_overflow, 0u);
  EXPECT_GT(std::abs(rig.master().feedback(0).position_counts), 10);  // it did move
}

// Drops each frame with probability p (seeded, deterministic) once armed, and counts what it
// dropped by kind and node.
class RandomLoss final : public hal::FaultInjector {
 public:
  explicit RandomLoss(double p, std::uint64_t seed) : p_(p), rng_(seed) {}
  hal::FaultDecision on_transmit(const hal::CanFrame& f, std::size_t,
                                 std::uint64_t) noexcept override {
    hal::FaultDecision d{};
    const std::uint32_t base = f.id & 0x780, node = f.id & 0x7F;
    if (node >= 1 && node <= 3 && (base == 0x200 || base == 0x300)) ++rpdo_sent[node];
    if (!armed) return d;
    if (std::uniform_real_distribution<double>(0, 1)(rng_) >= p_) return d;
    d.action = hal::FaultAction::kDrop;
    ++dropped;
    if (f.id == 0x080) {
      ++sync_dropped;
    } else if (node >= 1 && node <= 3 && base == 0x180) {
      ++tpdo1_dropped[node];
    } else if (node >= 1 && node <= 3 && (base == 0x200 || base == 0x300)) {
      ++rpdo_dropped[node];
    } else if (node >= 1 && node <= 3 && base == 0x280) {
      ++tpdo2_dropped[node];
    } else if (node >= 1 && node <= 3 && base == 0x700) {
      ++heartbeat_dropped[node];
    } else if (f.id == 0x77F) {
      ++controller_heartbeat_dropped;
    } else {
      ++other_dropped;
    }
    return d;
  }
  bool armed = false;
  std::uint64_t dropped = 0, sync_dropped = 0, other_dropped = 0;
  std::uint64_t tpdo1_dropped[4]{}, rpdo_dropped[4]{}, rpdo_sent[4]{}, tpdo2_dropped[4]{};
  std::uint64_t heartbeat_dropped[4]{}, controller_heartbeat_dropped = 0;

 private:
  double p_;
  std::mt19937_64 rng_;
};

TEST(CanopenMasterEmulator, OnePercentLossIsDetectedAndCounted) {
  LockstepRig rig;
  RandomLoss loss(0.01, 20261214);
  rig.bus().set_fault_injector(&loss);
  ASSERT_TRUE(rig.start_up());
  ASSERT_TRUE(rig.enable());
  std::uint64_t missed0[3], rx0[3], sent0[4], hb0[3], sw0[3];
  for (std::size_t n = 0; n < 4; ++n) sent0[n] = loss.rpdo_sent[n];
  for (std::size_t i = 0; i < 3; ++i) {
    missed0[i] = rig.master().feedback(i).tpdo_missed;
    hb0[i] = rig.master().feedback(i).heartbeat_missed;
    sw0[i] = rig.master().feedback(i).statusword_missed;
    rx0[i] = rig.drive(i).pdo().rpdos_received();
  }
  const std::uint64_t bus_dropped0 = rig.bus().counters().fault_dropped;
  loss.armed = true;
  for (int k = 0; k < 10'000; ++k) rig.cycle();
  loss.armed = false;
  // The last SYNC's TPDOs are tallied at the next begin_cycle; a heartbeat or statusword lost in
  // the last period shows as a gap when the next one arrives.
  for (int k = 0; k < 250; ++k) rig.cycle();
  // Lost controller heartbeats are the drives' to notice (1016: only after 50 ms of silence,
  // never with 1 % loss); nothing else may have been dropped.
  EXPECT_EQ(loss.other_dropped, 0u);
  std::uint64_t accounted = loss.sync_dropped + loss.controller_heartbeat_dropped;
  for (std::size_t i = 0; i < 3; ++i) {
    const NodeId n = static_cast<NodeId>(i + 1);
    const DriveFeedback& fb = rig.master().feedback(i);
    // Every lost SYNC and every lost TPDO1 of this drive is one missed cycle, no more, no less.
    EXPECT_EQ(fb.tpdo_missed - missed0[i], loss.sync_dropped + loss.tpdo1_dropped[n])
        << "drive " << i;
    EXPECT_EQ(fb.tpdo_late, 0u);
    // Every lost RPDO is one the drive did not receive.
    EXPECT_EQ(rig.drive(i).pdo().rpdos_received() - rx0[i],
              loss.rpdo_sent[n] - sent0[n] - loss.rpdo_dropped[n])
        << "drive " << i;
    // Every lost heartbeat and event-timer statusword shows as a gap in its period.
    EXPECT_EQ(fb.heartbeat_missed - hb0[i], loss.heartbeat_dropped[n]) << "drive " << i;
    EXPECT_EQ(fb.statusword_missed - sw0[i], loss.tpdo2_dropped[n]) << "drive " << i;
    EXPECT_FALSE(fb.heartbeat_lost);
    EXPECT_EQ(fb.state, cia402::State::kOperationEnabled);
    accounted += loss.tpdo1_dropped[n] + loss.rpdo_dropped[n] + loss.tpdo2_dropped[n] +
                 loss.heartbeat_dropped[n];
  }
  EXPECT_EQ(accounted, loss.dropped);
  EXPECT_EQ(rig.bus().counters().fault_dropped - bus_dropped0, loss.dropped);
  EXPECT_GT(loss.dropped, 400u);  // about 1 % of ~72,000 frames
  std::printf(
      "1 %% loss over 10,000 cycles: %llu frames dropped (%llu SYNC, TPDO1 %llu/%llu/%llu, "
      "RPDO %llu/%llu/%llu, controller heartbeat %llu)\n",
      static_cast<unsigned long long>(loss.dropped),
      static_cast<unsigned long long>(loss.sync_dropped),
      static_cast<unsigned long long>(loss.tpdo1_dropped[1]),
      static_cast<unsigned long long>(loss.tpdo1_dropped[2]),
      static_cast<unsigned long long>(loss.tpdo1_dropped[3]),
      static_cast<unsigned long long>(loss.rpdo_dropped[1]),
      static_cast<unsigned long long>(loss.rpdo_dropped[2]),
      static_cast<unsigned long long>(loss.rpdo_dropped[3]),
      static_cast<unsigned long long>(loss.controller_heartbeat_dropped));
}

}  // namespace
}  // namespace hip::canopen

namespace hip::canopen {
namespace {

TEST(CanopenMasterEmulator, FaultThenFaultResetThenReEnable) {
  test::LockstepRig rig({.drives = 1}, test::LockstepRig::default_master_config(1));
  ASSERT_TRUE(rig.start_up());
  ASSERT_TRUE(rig.enable());
  rig.drive(0).inject(sim::epos::Fault::kUndervoltage, true);
  ASSERT_TRUE(
      rig.run_until([&] { return rig.master().feedback(0).state == cia402::State::kFault; }, 500));
  rig.cycle();
  const DriveFeedback& fb = rig.master().feedback(0);
  EXPECT_EQ(fb.last_emcy, 0x3220);
  EXPECT_EQ(fb.error.code, DriveError::kFault);
  EXPECT_EQ(fb.error.last_emcy, 0x3220);
  EXPECT_EQ(emcy_name(fb.error.last_emcy), "undervoltage");
  // Cause still present: the reset does not stick (the drive faults again or stays in fault),
  // and the master says so.
  rig.request_all(&Cia402Drive::fault_reset);
  rig.run_until([&] { return rig.master().feedback(0).error.code != DriveError::kNone; }, 300);
  const DriveError again = rig.master().feedback(0).error.code;
  EXPECT_TRUE(again == DriveError::kFault || again == DriveError::kFaultResetTimeout)
      << drive_error_name(again);
  EXPECT_EQ(rig.drive(0).state(), cia402::State::kFault);
  // Cause cleared: the rising edge of bit 7 brings the drive to switch on disabled.
  rig.drive(0).inject(sim::epos::Fault::kUndervoltage, false);
  rig.request_all(&Cia402Drive::fault_reset);
  ASSERT_TRUE(rig.run_until(
      [&] { return rig.master().feedback(0).state == cia402::State::kSwitchOnDisabled; }, 300));
  EXPECT_EQ(rig.drive(0).last_transition(), 15);
  EXPECT_TRUE(rig.enable());
  EXPECT_FALSE(rig.master().feedback(0).error.code != DriveError::kNone);
}

TEST(CanopenMasterEmulator, QuickStopAndDisableFromTheMaster) {
  test::LockstepRig rig({.drives = 3}, test::LockstepRig::default_master_config(3));
  ASSERT_TRUE(rig.start_up());
  ASSERT_TRUE(rig.enable());
  rig.request_all(&Cia402Drive::quick_stop);
  ASSERT_TRUE(rig.run_until(
      [&] {
        for (std::size_t i = 0; i < 3; ++i)
          if (!rig.master().drive(i).at_goal()) return false;
        return true;
      },
      300));
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(rig.drive(i).state(), cia402::State::kQuickStopActive);
    EXPECT_EQ(rig.drive(i).last_transition(), 11);
    EXPECT_FALSE(rig.master().drive(i).has_error());
  }
  rig.request_all(&Cia402Drive::disable);
  ASSERT_TRUE(rig.run_until(
      [&] {
        for (std::size_t i = 0; i < 3; ++i)
          if (rig.drive(i).state() != cia402::State::kReadyToSwitchOn) return false;
        return true;
      },
      300));
  EXPECT_TRUE(rig.enable());
}

TEST(CanopenMasterEmulator, AbsentDriveIsABootTimeoutAfterResets) {
  test::LockstepRig rig({.drives = 1}, test::LockstepRig::default_master_config(1));
  rig.start_recording();
  rig.master().start(0);  // the drive is never powered
  rig.run_until([&] { return rig.master().phase() == MasterPhase::kFailed; }, 5000);
  EXPECT_EQ(rig.master().error().code, MasterError::kBootTimeout);
  EXPECT_EQ(rig.master().error().node, 1);
  int resets = 0;
  for (const auto& l : rig.transcript()) resets += l.find(" 000#8201") != std::string::npos;
  EXPECT_EQ(resets, 3);
}

// A drive whose SDO answers come 60 ms late, past the master's 50 ms timeout: once during the
// configuration (its 6th answer) and once at the start-up statusword read. The master asks again
// each time; the late answers, which arrive during the next transfer, are dropped as the previous
// transfer's, and the drive starts, configured as without the delays.
TEST(CanopenMasterEmulator, LateSdoAnswersAreAskedAgainAndTheDriveStarts) {
  const MasterConfig mc = test::LockstepRig::default_master_config(1);
  const std::size_t steps = build_drive_config(mc.drive_params, 1).count;
  test::LockstepRig rig({.drives = 1}, mc);
  hal::FaultRules faults;
  hal::FaultRule late{};
  late.match = hal::CanFilter{0x581, 0x7FF, false, true};
  late.decision.action = hal::FaultAction::kDelay;
  late.decision.delay = 60'000'000;
  late.after = 5;
  late.count = 1;
  ASSERT_TRUE(faults.add(late));
  // The statusword read's answer: after every step's answers (a write and a read-back each, the
  // three identity objects only read). A rule counts the frames it sees: the one delayed above is
  // the first rule's, and its repeat's answer takes its place.
  late.after = static_cast<std::uint32_t>(2 * steps - 3);
  ASSERT_TRUE(faults.add(late));
  rig.bus().set_fault_injector(&faults);
  rig.start_recording();
  ASSERT_TRUE(rig.start_up()) << master_phase_name(rig.master().phase()) << ": "
                              << rig.master().error().name() << " step "
                              << rig.master().error().config.step << " "
                              << rig.master().error().config.what();
  EXPECT_EQ(faults.applied(0), 1u);
  EXPECT_EQ(faults.applied(1), 1u);
  int status_reads = 0, requests = 0, aborts = 0;
  for (const auto& l : rig.transcript()) {
    status_reads += l.find(" 601#40416000") != std::string::npos;
    requests += l.find(" 601#") != std::string::npos;
    aborts += l.find(" 601#80") != std::string::npos;
  }
  EXPECT_EQ(aborts, 2);        // one per timeout
  EXPECT_EQ(status_reads, 2);  // asked again after the timeout
  // Every step's write and read-back, the statusword read, and the two repeats; the client's
  // aborts after each timeout (601#80...) are requests on the wire too.
  EXPECT_EQ(requests, static_cast<int>((steps - 3) + steps + 1 + 2 + 2));
  EXPECT_EQ(rig.drive(0).od().get(od::kModesOfOperation), 10);
  EXPECT_EQ(rig.drive(0).nmt_state(), NmtState::kOperational);
}

TEST(CanopenMasterEmulator, RefusedConfigurationNamesStepObjectAndAbort) {
  MasterConfig mc = test::LockstepRig::default_master_config(1);
  mc.drive_params.current_limit_mA = 1'000'000;  // above the EPOS4 50/5's 3001:02 range
  test::LockstepRig rig({.drives = 1}, mc);
  EXPECT_FALSE(rig.start_up());
  const MasterErrorInfo& e = rig.master().error();
  EXPECT_EQ(e.code, MasterError::kConfigFailed);
  EXPECT_EQ(e.node, 1);
  EXPECT_EQ(e.config.object, od::kOutputCurrentLimit);
  EXPECT_FALSE(e.config.verifying);
  EXPECT_EQ(e.config.sdo, SdoError::kServerAbort);
  EXPECT_EQ(e.config.what(), sdo_abort_name(e.config.abort));
  EXPECT_NE(e.config.abort, SdoAbort::kNone);
}

TEST(CanopenMasterEmulator, DriveOfAnotherIdentityIsRefusedBeforeAnyWrite) {
  MasterConfig mc = test::LockstepRig::default_master_config(1);
  mc.drive_params.vendor_id = 0x00000123;  // the emulator answers maxon's 0xFB
  test::LockstepRig rig({.drives = 1}, mc);
  rig.start_recording();
  EXPECT_FALSE(rig.start_up());
  const MasterErrorInfo& e = rig.master().error();
  EXPECT_EQ(e.code, MasterError::kIdentityMismatch);
  EXPECT_EQ(e.name(), "drive identity mismatch");
  EXPECT_EQ(e.node, 1);
  EXPECT_EQ(e.config.object, od::kVendorId);
  EXPECT_EQ(e.config.read, 0x000000FBu);
  EXPECT_TRUE(e.config.identity);
  // Reads of 1000 and 1018:01 only: no SDO download (command byte 0x2x) reached the drive.
  int downloads = 0, uploads = 0;
  for (const auto& l : rig.transcript()) {
    if (l.find("vbus 601#2") != std::string::npos) ++downloads;
    if (l.find("vbus 601#40") != std::string::npos) ++uploads;
  }
  EXPECT_EQ(downloads, 0);
  EXPECT_EQ(uploads, 2);
}

TEST(CanopenMasterEmulator, UnusableMasterConfigIsRefusedBeforeAnyFrame) {
  MasterConfig mc = test::LockstepRig::default_master_config(2);
  mc.drives[1].node = 1;  // duplicate node id
  test::LockstepRig rig({.drives = 2}, mc);
  rig.start_recording();
  EXPECT_FALSE(rig.start_up(10));
  EXPECT_EQ(rig.master().error().code, MasterError::kBadConfig);
  MasterConfig zero = test::LockstepRig::default_master_config(1);
  zero.drive_params.encoder_pulses = 0;
  test::LockstepRig rig2({.drives = 1}, zero);
  EXPECT_FALSE(rig2.start_up(10));
  EXPECT_EQ(rig2.master().error().code, MasterError::kBadConfig);
  for (const auto& l : rig.transcript()) EXPECT_EQ(l.find("vbus 601"), std::string::npos) << l;
}

TEST(CanopenMasterEmulator, DriveRebootWhileRunningIsReconfiguredAndLeftDisabled) {
  test::LockstepRig rig({.drives = 3}, test::LockstepRig::default_master_config(3));
  ASSERT_TRUE(rig.start_up());
  ASSERT_TRUE(rig.enable());
  rig.drive(1).power_on(rig.clock().now());  // node 2 resets under our feet
  for (int k = 0; k < 5; ++k) rig.cycle();
  EXPECT_EQ(rig.master().error().code, MasterError::kNone);
  EXPECT_EQ(rig.master().feedback(1).reboots, 1u);
  EXPECT_FALSE(rig.master().feedback(1).started);  // out of the cycle while it is configured
  EXPECT_FALSE(rig.master().feedback(1).fresh);
  EXPECT_TRUE(rig.master().operational());  // the other two keep their cycle
  EXPECT_TRUE(rig.master().feedback(0).fresh);
  EXPECT_TRUE(rig.master().feedback(2).fresh);
  // Configured again (the whole table with read-back), started, in the cycle, and not enabled.
  ASSERT_TRUE(rig.run_until([&] { return rig.master().feedback(1).started; }, 2000));
  for (int k = 0; k < 20; ++k) rig.cycle();
  EXPECT_TRUE(rig.master().feedback(1).fresh);
  EXPECT_EQ(rig.drive(1).state(), cia402::State::kSwitchOnDisabled);
  EXPECT_EQ(rig.master().feedback(1).state, cia402::State::kSwitchOnDisabled);
  EXPECT_EQ(rig.drive(0).state(), cia402::State::kOperationEnabled);
  // Only a new request enables it.
  rig.request_all(&Cia402Drive::enable);
  ASSERT_TRUE(
      rig.run_until([&] { return rig.master().all_enabled() && rig.all_drives_enabled(); }, 200));
}

}  // namespace
}  // namespace hip::canopen

namespace hip::canopen {
namespace {

// The rig's master configuration, period and bit rate through the one input builder
// (bus_load_input) and the start-up line, with the controller's one host frame per period.
TEST(CanopenMasterEmulator, StartUpLineReportsTheConfiguredLoad) {
  const test::RigOptions o{};
  test::LockstepRig rig(o);
  const BusLoadInput in =
      bus_load_input(test::LockstepRig::default_master_config(3), o.bitrate, o.period, 1);
  std::array<char, 256> buf{};
  const std::size_t n = format_bus_load(in, cyclic_bus_load(in), buf);
  const std::string line(buf.data(), n);
  EXPECT_NE(
      line.find("3 drives, 1000 us period, 1000000 bit/s: cyclic worst case 565 bits (56.5 %"),
      std::string::npos)
      << line;
  EXPECT_DOUBLE_EQ(cyclic_bus_load(in).worst_pct, 56.5);
  // The measured medium occupancy of the cyclic traffic stays within the computed worst case.
  ASSERT_TRUE(rig.start_up());
  ASSERT_TRUE(rig.enable());
  const std::uint64_t bits0 = rig.bus().counters().bits;
  for (int k = 0; k < 1000; ++k) rig.cycle();
  const double per_cycle = static_cast<double>(rig.bus().counters().bits - bits0) / 1000.0;
  std::printf(
      "measured bus occupancy: %.1f bits per 1 ms cycle (all traffic, worst-case stuffing)\n",
      per_cycle);
  EXPECT_GE(per_cycle, 565.0);  // cyclic set plus heartbeats and event-timer statuswords
  // The controller's 65-bit heartbeat every 5 ms, the drives' 3 x 65 bits every 10 ms and
  // 3 x 75 bits of statuswords every 100 ms: 34.75 bits per cycle.
  EXPECT_LE(per_cycle, 565.0 + 36.0);
}

}  // namespace
}  // namespace hip::canopen

namespace hip::canopen {
namespace {

TEST(CanopenMasterEmulator, LateAndMalformedTpdosAreCountedNeverUsed) {
  test::LockstepRig rig({.drives = 1}, test::LockstepRig::default_master_config(1));
  ASSERT_TRUE(rig.start_up());
  ASSERT_TRUE(rig.enable());
  rig.targets()[0] = 0.05 * 0.151;
  for (int k = 0; k < 20; ++k) rig.cycle();
  // The next TPDO1 of node 1 is held back 500 us: it arrives after the collect deadline.
  hal::FaultRules faults;
  hal::FaultRule rule{};
  rule.match = hal::CanFilter{0x181, 0x7FF, false, true};
  rule.decision.action = hal::FaultAction::kDelay;
  rule.decision.delay = 500'000;
  rule.count = 1;
  ASSERT_TRUE(faults.add(rule));
  rig.bus().set_fault_injector(&faults);
  const DriveFeedback& fb = rig.master().feedback(0);
  const std::int32_t before = fb.position_counts;
  rig.cycle();
  EXPECT_FALSE(fb.fresh);
  EXPECT_EQ(fb.position_counts, before);  // the last value stays, marked stale
  rig.cycle();                            // the late one is drained and counted, not used
  EXPECT_TRUE(fb.fresh);
  EXPECT_EQ(fb.tpdo_late, 1u);
  EXPECT_EQ(fb.tpdo_missed, 1u);
  // A TPDO1 of the wrong length (3 bytes instead of 4) is a PDO error, never a value.
  hal::VirtualEndpoint* rogue = rig.bus().open_endpoint();
  ASSERT_NE(rogue, nullptr);
  hal::CanFrame bad{};
  bad.id = 0x181;
  bad.len = 3;
  bad.data = {1, 2, 3};
  ASSERT_EQ(rogue->send(bad), hal::SendStatus::kOk);
  rig.cycle();
  EXPECT_EQ(fb.pdo_errors, 1u);
  EXPECT_TRUE(fb.fresh);  // the drive's own TPDO1 of this cycle
  EXPECT_EQ(fb.tpdo_missed, 1u);
}

}  // namespace
}  // namespace hip::canopen

namespace hip::canopen {
namespace {

TEST(CanopenMasterEmulator, NmtStopAndPreOperationalAreSeenInTheHeartbeat) {
  test::LockstepRig rig({.drives = 2}, test::LockstepRig::default_master_config(2));
  ASSERT_TRUE(rig.start_up());
  for (int k = 0; k < 20; ++k) rig.cycle();
  EXPECT_EQ(rig.master().feedback(1).nmt, NmtState::kOperational);
  ASSERT_TRUE(rig.master().nmt(NmtCommand::kStop, 2));
  for (int k = 0; k < 20; ++k) rig.cycle();
  EXPECT_EQ(rig.drive(1).nmt_state(), NmtState::kStopped);
  EXPECT_EQ(rig.master().feedback(1).nmt, NmtState::kStopped);
  EXPECT_GT(rig.master().feedback(1).tpdo_missed, 10u);  // a stopped node sends no PDOs: visible
  EXPECT_EQ(rig.master().feedback(0).tpdo_missed, 0u);
  ASSERT_TRUE(rig.master().nmt(NmtCommand::kEnterPreOperational, 0));
  for (int k = 0; k < 20; ++k) rig.cycle();
  EXPECT_EQ(rig.master().feedback(0).nmt, NmtState::kPreOperational);
  EXPECT_EQ(rig.master().feedback(1).nmt, NmtState::kPreOperational);
}

}  // namespace
}  // namespace hip::canopen
