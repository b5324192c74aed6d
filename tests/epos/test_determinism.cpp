// tests/epos/test_determinism.cpp: lockstep determinism: the same calls in virtual time give
// bit-identical frames (ids, data, timestamps) and motor commands, run after run.
#include "tests/epos/drive_harness.hpp"

namespace hip::sim::epos::test {
namespace {

namespace od = canopen::od;

struct Trace {
  std::vector<hal::CanFrame> frames;
  std::vector<double> currents;
};

Trace run_scenario() {
  Harness h(2);
  Trace t;
  const auto keep = [&] {
    for (const auto& f : h.take()) t.frames.push_back(f);
  };
  EXPECT_EQ(h.write(od::kProducerHeartbeat, 5, 2), 0u);
  EXPECT_EQ(h.write(od::kModesOfOperation, 9, 1), 0u);
  EXPECT_EQ(h.write(0x1801, 1, 0x40000282, 4), 0u);  // TPDO2 {6041, 6061} valid, every SYNC
  EXPECT_EQ(h.write(0x1801, 2, 1, 1), 0u);
  h.nmt(canopen::NmtCommand::kStart);
  h.send(0x302, {0x06, 0x00, 0x09});  // RPDO2 {6040, 6060}, event-driven
  h.send(0x302, {0x0F, 0x00, 0x09});
  EXPECT_EQ(h.write(od::kTargetVelocity, 1200, 4), 0u);
  for (int cycle = 0; cycle < 300; ++cycle) {
    h.sync();
    for (int i = 0; i < 10; ++i) {
      h.step();
      t.currents.push_back(h.drive.last_command().current_demand_A);
    }
    keep();
  }
  EXPECT_EQ(h.drive.od().get(od::kModesOfOperationDisplay), 9);  // switched by the RPDO
  EXPECT_NEAR(h.motor.velocity_rad_s(), 1200 * 6.283185307179586 / 60, 2.0);
  h.drive.inject(Fault::kOvervoltage);
  h.run_ms(300);
  keep();
  return t;
}

TEST(EposDeterminism, SameCallsSameFrames) {
  const Trace a = run_scenario();
  const Trace b = run_scenario();
  ASSERT_EQ(a.frames.size(), b.frames.size());
  ASSERT_GT(a.frames.size(), 420u);  // 300 TPDO2 (one per SYNC), 120 heartbeats, events, EMCY
  for (std::size_t i = 0; i < a.frames.size(); ++i) {
    EXPECT_EQ(a.frames[i].id, b.frames[i].id) << i;
    EXPECT_EQ(a.frames[i].len, b.frames[i].len) << i;
    EXPECT_EQ(a.frames[i].data, b.frames[i].data) << i;
    EXPECT_EQ(a.frames[i].timestamp, b.frames[i].timestamp) << i;
  }
  EXPECT_EQ(a.currents, b.currents);  // bit-identical doubles
}

}  // namespace
}  // namespace hip::sim::epos::test
