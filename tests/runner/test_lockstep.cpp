// tests/runner/test_lockstep.cpp: the lockstep runner itself: bit-identical logs for the same
// seed (and different ones for another seed), the watchdog failing loudly with the name of who
// did not answer, and the sign and unit conventions end to end on each axis: a positive motor
// torque becomes a positive per-mille target in the RPDO on the bus, turns the platform's link
// positive and the counts in that drive's TPDO up.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <string>

#include "firmware/canopen/cia301.hpp"
#include "firmware/control/default_config.hpp"
#include "firmware/model/default_parameters.hpp"
#include "hal/can_text.hpp"
#include "sim/runner/lockstep_runner.hpp"

namespace hip::sim::runner {
namespace {

LockstepOptions options(std::uint64_t seed) {
  LockstepOptions o;
  o.plant_parameters = model::default_parameters<double>();
  o.controller = control::default_controller_config<double>(o.plant_parameters);
  o.seed = seed;
  return o;
}

struct Logs {
  std::string telemetry;
  std::string bus;
};

Logs short_run(std::uint64_t seed) {
  LockstepRunner r(options(seed));
  r.bring_up();
  r.host().command(control::CommandType::kMoveTo, Eigen::Vector3d(0.1, -0.05, 0.05));
  r.run(400);
  Logs l;
  l.telemetry = r.telemetry().csv();
  for (const auto& s : r.bus_log()) l.bus += s + "\n";
  return l;
}

TEST(RunnerLockstep, SameSeedGivesBitIdenticalLogs) {
  const Logs a = short_run(7), b = short_run(7), c = short_run(8);
  ASSERT_GT(a.telemetry.size(), 10000u);
  ASSERT_GT(a.bus.size(), 10000u);
  EXPECT_TRUE(a.telemetry == b.telemetry);
  EXPECT_TRUE(a.bus == b.bus);
  EXPECT_FALSE(a.bus == c.bus);  // the seed matters: power-up times and encoder offsets differ
}

// hip-firmware's Ctrl-C in the middle of a motion: the node disables the drives at once
// (controller_node.hpp), and the core, told it is shutting down, takes that for no fault.
TEST(RunnerLockstep, ShutdownDuringAMotionDisablesWithoutAFault) {
  LockstepRunner r(options(1));
  r.bring_up();
  r.host().command(control::CommandType::kRunPaper);
  r.run_until([&] { return r.node().controller().mode() == control::Mode::kMoving; }, 200,
              "the motion");
  r.run(1500);
  ASSERT_EQ(r.node().controller().mode(), control::Mode::kMoving);
  r.node().request_shutdown(r.now());
  r.run_until([&] { return r.node().shutdown_done(); }, 200, "the shutdown");
  EXPECT_TRUE(r.node().shutdown_confirmed());
  EXPECT_EQ(r.node().controller().supervisor().count(), 0u)
      << control::fault_name(r.node().controller().supervisor().fault(0).code);
  EXPECT_EQ(r.node().controller().mode(), control::Mode::kReady);
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(r.drive(i).state(), canopen::cia402::State::kSwitchOnDisabled) << i;
}

TEST(RunnerLockstep, WatchdogNamesTheDriveThatStoppedAnswering) {
  LockstepRunner r(options(1));
  r.bring_up();
  hal::FaultRule drop;
  drop.match = {canopen::cob::kTpdo1 + 2, hal::kStdIdMask, false, true};
  drop.decision.action = hal::FaultAction::kDrop;
  ASSERT_TRUE(r.faults().add(drop));
  try {
    r.run(200);
    FAIL() << "the watchdog did not fire";
  } catch (const LockstepStall& e) {
    std::printf("[watchdog] %s\n", e.what());
    EXPECT_NE(std::string(e.what()).find("drive 2 (node 2) sent no TPDO for 50 cycles"),
              std::string::npos)
        << e.what();
  }
}

TEST(RunnerLockstep, WatchdogNamesTheNodeStuckInConfiguration) {
  LockstepOptions o = options(1);
  o.config_timeout = 1'000'000'000;
  LockstepRunner r(o);
  hal::FaultRule drop;  // node 3 never answers an SDO
  drop.match = {canopen::cob::kSdoTx + 3, hal::kStdIdMask, false, true};
  drop.decision.action = hal::FaultAction::kDrop;
  ASSERT_TRUE(r.faults().add(drop));
  try {
    r.bring_up();
    FAIL() << "the watchdog did not fire";
  } catch (const LockstepStall& e) {
    std::printf("[watchdog] %s\n", e.what());
    const std::string w = e.what();
    // Either the master gave up on node 3 (its SDO timed out), or the node stayed configuring.
    EXPECT_TRUE(w.find("node 3") != std::string::npos ||
                w.find("stuck in configuration") != std::string::npos)
        << w;
  }
}

// Reads the little-endian signed field of `bytes` bytes at `at` from the last frame with `id`.
bool last_field(const std::vector<std::string>& log, std::uint32_t id, int at, int bytes,
                std::int64_t& v) {
  for (auto it = log.rbegin(); it != log.rend(); ++it) {
    const auto p = hal::parse_candump_log(*it);
    if (!p.ok || p.line.frame.id != id || p.line.frame.len < at + bytes) continue;
    std::uint64_t u = 0;
    for (int b = 0; b < bytes; ++b)
      u |= std::uint64_t{p.line.frame.data[static_cast<std::size_t>(at + b)]} << (8 * b);
    const int shift = 64 - 8 * bytes;
    v = static_cast<std::int64_t>(u << shift) >> shift;
    return true;
  }
  return false;
}

TEST(RunnerLockstep, PositiveTorqueOnEachAxisMovesItPositiveEndToEnd) {
  for (int axis = 0; axis < 3; ++axis) {
    LockstepOptions o = options(3);
    o.plant.gravity = false;
    LockstepRunner r(o);
    r.bring_up();
    const Eigen::Vector3d theta0 = r.plant().theta();
    std::int64_t counts0 = 0;
    ASSERT_TRUE(last_field(r.bus_log(), canopen::cob::kTpdo1 + static_cast<std::uint32_t>(axis + 1),
                           0, 4, counts0));
    std::array<double, 3> tau{};
    tau[static_cast<std::size_t>(axis)] =
        0.03;  // N m at the motor shaft: 199 per mille of 151 mN m
    r.override_torque(tau);
    r.run(40);
    std::int64_t permille = 0, counts1 = 0;
    ASSERT_TRUE(last_field(r.bus_log(), canopen::cob::kRpdo1 + static_cast<std::uint32_t>(axis + 1),
                           0, 2, permille));
    ASSERT_TRUE(last_field(r.bus_log(), canopen::cob::kTpdo1 + static_cast<std::uint32_t>(axis + 1),
                           0, 4, counts1));
    EXPECT_EQ(permille, 199) << "axis " << axis;
    const Eigen::Vector3d dtheta = r.plant().theta() - theta0;
    EXPECT_GT(dtheta(axis), 1e-3) << "axis " << axis;
    EXPECT_GT(counts1 - counts0, 0) << "axis " << axis;
    // The counts say the same angle as the plant (4096 counts per turn, direct drive).
    EXPECT_NEAR(static_cast<double>(counts1 - counts0) * 2 * M_PI / 4096.0,
                r.plant().theta()(axis) - theta0(axis), 0.01)
        << "axis " << axis;
  }
}

}  // namespace
}  // namespace hip::sim::runner
