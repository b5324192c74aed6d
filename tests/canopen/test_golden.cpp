// tests/canopen/test_golden.cpp: golden CAN transcripts. Each scenario runs the master against
// one emulated EPOS4 (node 1) over the virtual bus at 1 Mbit/s and compares every frame on the
// medium (arrival time, COB-ID, data) with a reviewed file in tests/canopen/golden/, exactly.
// A difference fails with the first differing line. To regenerate after a reviewed, intended
// change: HIP_UPDATE_GOLDEN=1 ctest -R 'canopen.CanopenGolden' (see golden/README.md), then
// review the diff before committing. Never regenerated automatically.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "hal/virtual/fault_injection.hpp"
#include "tests/canopen/lockstep_rig.hpp"

namespace hip::canopen {
namespace {

using test::LockstepRig;

std::string golden_path(const std::string& name) {
  return std::string(HIP_GOLDEN_DIR) + "/" + name;
}

void check_golden(const std::string& name, const std::string& what,
                  const std::vector<std::string>& frames) {
  std::vector<std::string> lines;
  lines.push_back("# " + name + ": " + what);
  lines.push_back(
      "# master (node 0x7F) vs emulated EPOS4 node 1, virtual bus 1 Mbit/s, worst-case "
      "stuffing; (arrival s) bus COB-ID#data");
  lines.push_back(
      "# regenerate: HIP_UPDATE_GOLDEN=1 ctest -R canopen.CanopenGolden; review the diff");
  lines.insert(lines.end(), frames.begin(), frames.end());
  const std::string path = golden_path(name);
  if (const char* u = std::getenv("HIP_UPDATE_GOLDEN"); u != nullptr && std::string(u) == "1") {
    std::ofstream out(path);
    ASSERT_TRUE(out) << "cannot write " << path;
    for (const auto& l : lines) out << l << "\n";
    std::printf("updated %s (%zu frames)\n", path.c_str(), frames.size());
    return;
  }
  std::ifstream in(path);
  ASSERT_TRUE(in) << "missing golden file " << path << " (HIP_UPDATE_GOLDEN=1 to create it)";
  std::vector<std::string> want;
  for (std::string l; std::getline(in, l);) want.push_back(l);
  const std::size_t n = std::min(want.size(), lines.size());
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_EQ(lines[i], want[i]) << name << " line " << (i + 1) << " differs";
  }
  ASSERT_EQ(lines.size(), want.size()) << name << ": line count differs";
}

LockstepRig make_rig() { return LockstepRig({.drives = 1}, LockstepRig::default_master_config(1)); }

TEST(CanopenGolden, StartUp) {
  auto rig = make_rig();
  rig.start_recording();
  ASSERT_TRUE(rig.start_up());
  for (int k = 0; k < 3; ++k) rig.cycle();
  check_golden("startup.txt",
               "boot-up, configuration SDOs (write, read back), statusword read, NMT start, "
               "first SYNC/PDO cycles",
               rig.transcript());
}

TEST(CanopenGolden, EnableSequence) {
  auto rig = make_rig();
  ASSERT_TRUE(rig.start_up());
  for (int k = 0; k < 20; ++k) rig.cycle();
  rig.start_recording();
  ASSERT_TRUE(rig.enable());
  for (int k = 0; k < 2; ++k) rig.cycle();
  EXPECT_EQ(rig.master().feedback(0).state, cia402::State::kOperationEnabled);
  check_golden("enable.txt",
               "enable: RPDO2 controlword 0x0006, 0x0007, 0x000F; TPDO2 statusword answers",
               rig.transcript());
}

TEST(CanopenGolden, SegmentedSdoUpload) {
  auto rig = make_rig();
  ASSERT_TRUE(rig.start_up());
  for (int k = 0; k < 20; ++k) rig.cycle();
  rig.start_recording();
  SdoClient& sdo = rig.master().sdo(0);
  bool started = false;
  rig.on_collect = [&](LockstepRig& r) {  // a service request from the application's cycle
    if (!started) started = sdo.upload({0x100A, 0}, r.clock().now());
  };
  rig.cycle();
  ASSERT_TRUE(started);
  ASSERT_TRUE(rig.run_until([&] { return !sdo.busy(); }, 50));
  rig.cycle();
  ASSERT_EQ(sdo.state(), SdoState::kDone) << sdo_abort_name(sdo.result().abort);
  const auto d = sdo.data();
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(d.data()), d.size()),
            "hipjoint EPOS4 emulator, firmware 0x0150");
  check_golden("segmented_sdo.txt",
               "segmented upload of 100A (manufacturer software version) during operation",
               rig.transcript());
}

TEST(CanopenGolden, HeartbeatLossQuickStop) {
  auto rig = make_rig();
  ASSERT_TRUE(rig.start_up());
  ASSERT_TRUE(rig.enable());
  // Spin the motor up (10 % of rated torque for 50 ms) so the quick stop has a ramp to run.
  rig.targets()[0] = 0.1 * 0.151;
  for (int k = 0; k < 50; ++k) rig.cycle();
  // From now on the controller's heartbeat (0x77F) never reaches the drive.
  hal::FaultRules faults;
  hal::FaultRule rule{};
  rule.match = hal::CanFilter{0x77F, 0x7FF, false, true};
  rule.decision.action = hal::FaultAction::kDrop;
  ASSERT_TRUE(faults.add(rule));
  rig.bus().set_fault_injector(&faults);
  rig.start_recording();
  // 605A = 6: the ramp ends in Quick stop active at zero speed, held (statusword bit 10).
  ASSERT_TRUE(rig.run_until(
      [&] {
        const DriveFeedback& f = rig.master().feedback(0);
        return f.state == cia402::State::kQuickStopActive &&
               (f.statusword & cia402::sw::kTargetReached);
      },
      300));
  for (int k = 0; k < 20; ++k) rig.cycle();
  const DriveFeedback& fb = rig.master().feedback(0);
  EXPECT_EQ(fb.last_emcy, 0x8130);
  EXPECT_EQ(emcy_name(fb.last_emcy), "heartbeat error");
  EXPECT_EQ(fb.error.code, DriveError::kUnexpectedDisable);
  EXPECT_EQ(fb.error.last_emcy, 0x8130);
  EXPECT_EQ(rig.master().drive(0).goal(), DriveGoal::kQuickStop);
  EXPECT_EQ(rig.drive(0).state(), cia402::State::kQuickStopActive);  // still holding, powered
  EXPECT_EQ(rig.drive(0).last_transition(), 11);
  EXPECT_TRUE(rig.drive(0).last_command().power_stage_enabled);
  check_golden(
      "heartbeat_loss.txt",
      "controller heartbeat lost: drive EMCY 0x8130, quick stop (6007 = 3, 605A = 6): it stays in "
      "quick stop active, holding; the master holds quick stop (controlword 0x0002)",
      rig.transcript());
}

}  // namespace
}  // namespace hip::canopen
