// tests/app/test_no_allocation.cpp: no heap allocation in the node's cycle. operator new is
// replaced in this binary to count calls while the node's begin_cycle / finish_cycle run (the
// emulated drives and the rig may allocate; the firmware may not), over 10,000 cycles of
// start-up, enable, jog with keepalive, host commands, status frames, a refused move and an
// emergency stop with its reset.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "tests/app/node_rig.hpp"
#include "tests/common/allocation_counter.hpp"

namespace {
std::atomic<bool>& g_counting = hip::test::allocation_counting;
std::atomic<long>& g_allocations = hip::test::allocation_count;
}  // namespace

namespace hip::app::test {
namespace {

TEST(AppNoAllocation, TenThousandCyclesWithoutHeap) {
  NodeRig rig;
  rig.set_recording(false);
  rig.around_node = [](bool inside) { g_counting.store(inside); };  // the node's calls only
  int k = 0;
  auto cycles = [&](int n) {
    for (int i = 0; i < n; ++i, ++k) rig.cycle();
  };
  while (rig.node().controller().mode() != control::Mode::kReady && k < 3000) cycles(1);
  ASSERT_EQ(rig.node().controller().mode(), control::Mode::kReady);
  rig.command(host::Command::kEnable, 1);
  cycles(300);
  ASSERT_EQ(rig.node().controller().mode(), control::Mode::kEnabled);
  for (int i = 0; i < 1000; ++i) {
    if (i % 20 == 0)
      rig.jog(control::JogFrame::kPlatform, 0.05, 0.0, 0.0, static_cast<std::uint8_t>(i / 20));
    cycles(1);
  }
  cycles(600);  // keepalive lost: hold fault
  rig.command(host::Command::kDisable, 2);
  cycles(50);
  rig.command(host::Command::kFaultReset, 3);
  cycles(50);
  rig.gain(0, host::Gain::kKd, 0.001f, 4);
  rig.command(host::Command::kEnable, 5);
  cycles(300);
  rig.move(0.0, 1.5, 0.0, 6);
  cycles(10);
  rig.command(host::Command::kEmergencyStop, 7);
  cycles(50);
  rig.command(host::Command::kFaultReset, 8);
  cycles(50);
  while (k < 10'000) cycles(1);
  rig.around_node = nullptr;
  EXPECT_EQ(g_allocations.load(), 0) << "allocations during " << k << " cycles";
  EXPECT_GE(rig.cycles(), 10'000u);
}

}  // namespace
}  // namespace hip::app::test
