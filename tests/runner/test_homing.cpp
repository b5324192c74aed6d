// tests/runner/test_homing.cpp: homing of the uncalibrated machine in lockstep (firmware node,
// bus, three emulated EPOS4 in homing mode, the plant with its stops and index channels): from
// poses drawn from seeds, with the encoders reading 0 there and the firmware told nothing, the
// homing finds the true zero within one encoder count and ends enabled, holding, without a fault,
// with the runner's power-up seed varied along, and tells the host the offsets (StatusHoming);
// the paper trajectory then tracks as on the calibrated machine (near its stored baseline and
// within 1.5x of the calibrated run's); enable and motion are refused before homing.
#include <gtest/gtest.h>

#include <array>
#include <cstdlib>
#include <string>

#include "firmware/canopen/cia301.hpp"
#include "firmware/control/default_config.hpp"
#include "firmware/model/default_parameters.hpp"
#include "sim/runner/homing_run.hpp"
#include "sim/runner/paper_run.hpp"
#include "tests/common/baseline.hpp"

namespace hip::sim::runner {
namespace {

LockstepOptions uncalibrated(std::uint64_t seed, const model::HomingParameters<double>& h = {},
                             std::uint64_t runner_seed = 1) {
  const auto p = model::default_parameters<double>();
  LockstepOptions o = paper_options(p, p, true);
  o.seed = runner_seed;  // the drives' power-up times and heartbeat phases
  o.record_bus = false;
  use_unknown_start(o, seed, h);
  return o;
}

TEST(Homing, FindsTheTrueZeroWithinOneCount) {
  // Start pose and the runner's power-up seed vary together.
  for (std::uint64_t seed : {1u, 2u, 3u, 4u}) {
    LockstepOptions o = uncalibrated(seed, {}, seed);
    o.record_bus = true;
    LockstepRunner r(o);
    try {
      r.home();
    } catch (const LockstepStall& e) {
      const auto& sup = r.node().controller().supervisor();
      FAIL() << "seed " << seed << ": " << e.what() << " on axis " << int(sup.fault(0).axis)
             << " at cycle " << r.cycle_index() << ", homing phase "
             << int(r.node().homing().phase());
      continue;
    }
    const HomingFigures f = homing_figures(r);
    EXPECT_LE(f.home_error_counts, 1) << "seed " << seed << ": " << f.error_counts[0] << " "
                                      << f.error_counts[1] << " " << f.error_counts[2];
    EXPECT_GT(f.homing_time_s, 0.5);
    EXPECT_EQ(r.node().controller().mode(), control::Mode::kEnabled);
    EXPECT_EQ(r.node().controller().supervisor().count(), 0u);
    // What the host is told (StatusHoming, host_protocol.hpp): per axis the offset the master
    // uses and the sequence's time, on the bus within 0.2 s of the end (the sixth status slot
    // takes it every fourth turn, one axis a turn).
    r.run(200);
    std::array<bool, 3> seen{};
    for (const std::string& line : r.bus_log()) {
      const auto hash = line.find("6A7#");
      if (hash == std::string::npos) continue;
      std::array<unsigned, 8> b{};
      for (std::size_t k = 0; k < 8; ++k)
        b[k] = static_cast<unsigned>(std::stoul(line.substr(hash + 4 + 2 * k, 2), nullptr, 16));
      if (b[1] != 2 || b[0] > 2) continue;  // done, axis 0-2
      const auto offset = static_cast<std::int32_t>(b[2] | b[3] << 8 | b[4] << 16 | b[5] << 24);
      EXPECT_EQ(offset, r.node().master().units(b[0]).zero_offset)
          << "seed " << seed << " axis " << b[0];
      EXPECT_NEAR((b[6] | b[7] << 8) * 0.01, f.homing_time_s, 0.01) << "seed " << seed;
      seen[b[0]] = true;
    }
    EXPECT_TRUE(seen[0] && seen[1] && seen[2])
        << "seed " << seed << ": StatusHoming (done) for every axis";
  }
}

// Another planned method from the parameter file ([homing] method; a home command's arg picks the
// same plans, host_server.cpp): the index above the negative stop (-2), within one count as -1.
TEST(Homing, NegativeStopMethodFindsTheZero) {
  model::HomingParameters<double> h;
  h.method = -2;
  LockstepOptions o = uncalibrated(2, h, 1);
  LockstepRunner r(o);
  ASSERT_NO_THROW(r.home());
  const HomingFigures f = homing_figures(r);
  EXPECT_EQ(r.node().controller().mode(), control::Mode::kEnabled);
  EXPECT_LE(f.home_error_counts, 1)
      << f.error_counts[0] << " " << f.error_counts[1] << " " << f.error_counts[2];
}

TEST(Homing, PaperTrajectoryTracksAfterHoming) {
  LockstepRunner r(uncalibrated(1));
  PaperRunResult p;
  ASSERT_NO_THROW(p = run_paper(r));  // bring_up homes
  EXPECT_EQ(p.faults, 0u);
  EXPECT_EQ(homing_figures(r).home_error_counts, 0);
  test::expect_near_baseline(
      "closed_loop_homed_paper_rms_deg",
      "paper trajectory after homing an unknown start (seed 1): RMS error, deg", p.rms_error_deg);
  test::expect_near_baseline(
      "closed_loop_homed_paper_max_deg",
      "paper trajectory after homing an unknown start (seed 1): max error, deg", p.max_error_deg);
  // As the calibrated machine tracks (its stored figures).
  test::expect_near_baseline("closed_loop_paper_rms_deg",
                             "paper trajectory, default parameters: RMS error, deg",
                             p.rms_error_deg);
  test::expect_near_baseline("closed_loop_paper_max_deg",
                             "paper trajectory, default parameters: max error, deg",
                             p.max_error_deg);
}

TEST(Homing, MotionIsRefusedUntilHomed) {
  LockstepRunner r(uncalibrated(1));
  r.run_until([&] { return r.node().controller().mode() == control::Mode::kHomingRequired; }, 5000,
              "homing required");
  for (control::CommandType c : {control::CommandType::kEnable, control::CommandType::kRunPaper}) {
    r.host().command(c);
    r.run(3);
    EXPECT_FALSE(r.host().last_reply().accepted);
    EXPECT_EQ(r.host().last_reply().refusal, control::Refusal::kHomingRequired);
    EXPECT_EQ(r.node().controller().mode(), control::Mode::kHomingRequired);
  }
  r.run(500);
  for (int i = 0; i < 3; ++i)
    EXPECT_NE(r.drive(i).state(), canopen::cia402::State::kOperationEnabled);
}

// A drive that reboots after homing restarts its counter: the offsets are gone, and after the
// fault's reset the controller waits in homing required again instead of trusting a wrong zero.
TEST(Homing, DriveRebootInvalidatesTheOffsets) {
  LockstepRunner r(uncalibrated(1));
  ASSERT_NO_THROW(r.home());
  r.reboot_drive(2);
  r.run_until(
      [&] { return r.node().master().feedback(2).reboots > 0 && r.node().master().operational(); },
      3000, "drive 3 reconfigured after its reboot");
  r.run(200);
  r.host().command(control::CommandType::kReset);
  r.run_until([&] { return r.node().controller().mode() == control::Mode::kHomingRequired; }, 2000,
              "homing required after the reboot");
  r.host().command(control::CommandType::kEnable);
  r.run(3);
  EXPECT_EQ(r.host().last_reply().refusal, control::Refusal::kHomingRequired);
}

// The cycle the sequence is done in, motor 2's feedback (node 2's TPDO 1) is lost: the core takes
// the end of homing only on a cycle with every axis's theta in the new offsets (controller_node:
// homing_inputs), so the offset's jump is not read as motion (overspeed) and the hold keeps the
// pose the sequence left (without that, this run ends in overspeed). The same run twice (lockstep
// is deterministic): once to find that cycle, once with that frame dropped.
TEST(Homing, EndsOnlyWithEveryAxisFeedback) {
  using Phase = app::HomingSequence::Phase;
  auto start = [](LockstepRunner& r) {
    r.run_until([&] { return r.node().controller().mode() == control::Mode::kHomingRequired; },
                5000, "homing required");
    r.host().command(control::CommandType::kHome);
  };
  std::uint64_t done_cycle = 0;
  {
    LockstepRunner r(uncalibrated(1));
    start(r);
    r.run_until([&] { return r.node().homing().phase() == Phase::kDone; }, 60000, "homing done");
    done_cycle = r.cycle_index();
  }
  // From that cycle on, node 2's next TPDO 1 is dropped: the one the core would take the end in.
  LockstepRunner r(uncalibrated(1));
  start(r);
  r.run_until([&] { return r.cycle_index() >= done_cycle; }, 60000, "the cycle homing is done in");
  hal::FaultRule drop;
  drop.match = {canopen::cob::kTpdo1 + 2, hal::kStdIdMask, false, true};
  drop.decision.action = hal::FaultAction::kDrop;
  drop.count = 1;
  ASSERT_TRUE(r.faults().add(drop));
  r.run(500);
  ASSERT_EQ(r.faults().applied(0), 1u) << "the rule did not act";
  const auto& sup = r.node().controller().supervisor();
  EXPECT_EQ(r.node().controller().mode(), control::Mode::kEnabled)
      << control::fault_name(sup.count() ? sup.fault(0).code : control::FaultCode::kNone);
  EXPECT_EQ(sup.count(), 0u);
  EXPECT_LE(homing_figures(r).home_error_counts, 1);
}

}  // namespace
}  // namespace hip::sim::runner
