// tests/canopen/test_torque_probe.cpp: the torque probe (pdo_layout.hpp, canopen_master.hpp): the
// master remaps one drive's TPDO1 to position + torque actual (6077) in NMT pre-operational, the
// EPOS4 emulator serves 6077 in it every SYNC, the master decodes it (per mille of 6076 -> N m),
// and the cyclic bits counted on the medium in every period are the bus-load calculator's 585
// (58.5 %, within the 60 % budget; with the host frame every other period 65.25 %, within 70 %);
// then the probe moves to another drive and back to none.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "tests/canopen/lockstep_rig.hpp"

namespace hip::canopen {
namespace {

using test::LockstepRig;

// Worst-case bits of the cyclic frames (SYNC, RPDO1, TPDO1) per period in the transcript, from
// the first full period on; every period must have the same set.
std::vector<double> cyclic_bits_per_period(const std::vector<std::string>& lines, int drives) {
  std::vector<double> bits;
  long long first_period = -1;
  for (const std::string& l : lines) {
    unsigned long long s = 0, us = 0;
    unsigned id = 0;
    char data[32] = {0};
    if (std::sscanf(l.c_str(), "(%llu.%llu) vbus %X#%31s", &s, &us, &id, data) < 3) continue;
    const long long period = static_cast<long long>(s * 1000 + us / 1000);
    const bool cyclic = id == cob::kSync || (id > 0x200 && id <= 0x200u + drives) ||
                        (id > 0x180 && id <= 0x180u + drives);
    if (!cyclic) continue;
    if (first_period < 0) first_period = period;
    const auto k = static_cast<std::size_t>(period - first_period);
    if (bits.size() <= k) bits.resize(k + 1, 0.0);
    bits[k] += frame_bits_worst(static_cast<std::uint32_t>(std::string(data).size() / 2));
  }
  if (!bits.empty()) bits.pop_back();  // the last period may be cut off
  return bits;
}

bool probe_settled(LockstepRig& rig) { return !rig.master().remapping(); }

// The cyclic load of the rig's configuration with the probe the master has in force now.
BusLoad load_now(LockstepRig& rig) {
  const test::RigOptions o{};
  return cyclic_bus_load(rig.master().with_torque_probe(
      bus_load_input(LockstepRig::default_master_config(3), o.bitrate, o.period, 0)));
}

TEST(CanopenTorqueProbe, OneDriveAtATimeIs585BitsWithinTheBudget) {
  BusLoadInput in{1'000'000, 1000, 3, kMinimalCstLayout};
  in.probed_drives = 1;
  const BusLoad b = cyclic_bus_load(in);
  EXPECT_DOUBLE_EQ(b.worst_bits, 585);
  EXPECT_DOUBLE_EQ(b.worst_pct, 58.5);
  EXPECT_LE(b.worst_pct, kCyclicLoadBudgetPct);
  EXPECT_DOUBLE_EQ(b.with_host_pct, 72.0);  // a host frame every period: over the 70 % budget
  in.host_frame_periods = kProbeHostFramePeriods;  // as the node runs the probe
  EXPECT_DOUBLE_EQ(cyclic_bus_load(in).with_host_bits, 652.5);
  EXPECT_DOUBLE_EQ(cyclic_bus_load(in).with_host_pct, 65.25);
  EXPECT_LE(cyclic_bus_load(in).with_host_pct, kWithHostLoadBudgetPct);
  in.probed_drives = 3;
  EXPECT_DOUBLE_EQ(cyclic_bus_load(in).worst_bits, 625);  // = kTorqueActualCstLayout on all
  const PdoLayout p = with_torque_actual(kMinimalCstLayout);
  ASSERT_EQ(p.tpdo[0].mapping.count, 2);
  EXPECT_EQ(p.tpdo[0].mapping.entries[1], (PdoEntry{od::kTorqueActual, 16}));
  EXPECT_EQ(p.tpdo[0].mapping.bytes(), 6);
}

TEST(CanopenTorqueProbe, RemapServesTorqueActualAtTheMeasuredLoad) {
  LockstepRig rig;
  ASSERT_TRUE(rig.start_up());
  EXPECT_EQ(rig.master().torque_probe(), CanopenMaster::kNoProbe);
  EXPECT_FALSE(rig.master().request_torque_probe(3));  // no such drive
  ASSERT_TRUE(rig.master().request_torque_probe(1));
  ASSERT_TRUE(rig.run_until([&] { return probe_settled(rig); }, 500))
      << master_phase_name(rig.master().phase()) << " " << rig.master().error().config.what();
  ASSERT_TRUE(rig.master().operational());
  EXPECT_EQ(rig.master().torque_probe(), 1);
  EXPECT_EQ(rig.drive(1).od().get({0x1A00, 0}), 2);
  EXPECT_EQ(rig.drive(1).od().get({0x1A00, 2}), 0x60770010);
  EXPECT_EQ(rig.drive(0).od().get({0x1A00, 0}), 1);
  EXPECT_EQ(rig.drive(1).nmt_state(), NmtState::kOperational);
  EXPECT_EQ(load_now(rig).worst_bits, 585);
  EXPECT_EQ(rig.master().with_torque_probe(BusLoadInput{}).host_frame_periods,
            kProbeHostFramePeriods);

  ASSERT_TRUE(rig.enable()) << rig.master().feedback(1).error.name();
  rig.start_recording();
  int fresh = 0;
  double worst = 0;
  std::vector<double> sent;
  for (int k = 0; k < 500; ++k) {
    for (std::size_t i = 0; i < 3; ++i)
      rig.targets()[i] = 0.151 * 0.3 * std::sin(0.01 * k + static_cast<double>(i));
    sent.push_back(rig.targets()[1]);
    rig.cycle();
    for (std::size_t i = 0; i < 3; ++i)
      ASSERT_TRUE(rig.master().feedback(i).fresh) << i << " " << k;
    EXPECT_FALSE(rig.master().feedback(0).torque_fresh);
    const DriveFeedback& fb = rig.master().feedback(1);
    if (!fb.torque_fresh) continue;
    ++fresh;
    // The target sent in cycle k is applied at the SYNC of k + 1 and latched in 6077 at the SYNC
    // of k + 2 (TPDOs are encoded at the SYNC): what comes back is the target of two cycles
    // before, in per mille of 6076 (one step: 0.151 mN m), through the current loop.
    if (k >= 2) worst = std::max(worst, std::abs(fb.torque_actual - sent[k - 2]));
  }
  rig.stop_recording();
  EXPECT_EQ(fresh, 500);
  const auto bits = cyclic_bits_per_period(rig.transcript(), 3);
  ASSERT_GE(bits.size(), 400u);
  for (std::size_t k = 0; k < bits.size(); ++k) ASSERT_EQ(bits[k], 585) << "period " << k;
  EXPECT_EQ(rig.master().feedback(1).pdo_errors, 0u);
  EXPECT_EQ(rig.master().feedback(1).tpdo_missed, 0u);
  const auto& u = rig.master().units(1);
  EXPECT_LE(worst, 0.5e-3 * u.rated_torque + 1e-9);  // half a per mille step (motor shaft)
}

TEST(CanopenTorqueProbe, MovesToAnotherDriveAndBack) {
  LockstepRig rig;
  ASSERT_TRUE(rig.start_up());
  ASSERT_TRUE(rig.master().request_torque_probe(0));
  ASSERT_TRUE(rig.run_until([&] { return probe_settled(rig); }, 500));
  ASSERT_TRUE(rig.master().request_torque_probe(2));
  ASSERT_TRUE(rig.run_until([&] { return probe_settled(rig); }, 1000));
  EXPECT_EQ(rig.master().torque_probe(), 2);
  EXPECT_EQ(rig.drive(0).od().get({0x1A00, 0}), 1);
  EXPECT_EQ(rig.drive(2).od().get({0x1A00, 0}), 2);
  ASSERT_TRUE(rig.master().request_torque_probe(CanopenMaster::kNoProbe));
  ASSERT_TRUE(rig.run_until([&] { return probe_settled(rig); }, 500));
  EXPECT_EQ(rig.master().torque_probe(), CanopenMaster::kNoProbe);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(rig.drive(i).od().get({0x1A00, 0}), 1);
  EXPECT_EQ(load_now(rig).worst_bits, 565);
  EXPECT_EQ(rig.master().with_torque_probe(BusLoadInput{}).host_frame_periods, 1u);
  rig.cycle();
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_TRUE(rig.master().feedback(i).fresh);
    EXPECT_EQ(rig.master().feedback(i).state, cia402::State::kSwitchOnDisabled);
    EXPECT_EQ(rig.master().feedback(i).pdo_errors, 0u);
  }
}

}  // namespace
}  // namespace hip::canopen
