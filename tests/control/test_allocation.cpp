// tests/control/test_allocation.cpp: the control step never allocates. This binary counts every
// heap allocation (tests/common/allocation_counter.hpp); 10,000 steps that exercise every path the
// cycle has (bring-up, a planned move with its validation, the paper trajectory, jog, a fault and
// its reset, a table motion) must allocate nothing.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "tests/common/allocation_counter.hpp"
#include "tests/control/rig.hpp"

namespace {
std::atomic<bool>& g_counting = hip::test::allocation_counting;
std::atomic<long>& g_allocations = hip::test::allocation_count;
}  // namespace

namespace hip::control {
namespace {

using V = model::Vec3<double>;

TEST(ControlAllocation, TenThousandStepsAllocateNothing) {
  auto cfg = default_controller_config(model::default_parameters<double>());
  auto rig = std::make_unique<test::Rig>(cfg);  // the rig itself may allocate: before counting
  ASSERT_EQ(rig->ctl.load_table("0 0 0 0\n0.5 0.05 0.02 0\n1.0 0.1 0.05 0.02\n").status,
            TableStatus::kOk);
  rig->inject = nullptr;
  int steps = 0;
  bool visited[6] = {};
  auto step = [&](CommandType c = CommandType::kNone, const V& t = V::Zero()) {
    rig->step(c, t);
    ++steps;
    visited[static_cast<int>(rig->out.mode)] = true;
    if (rig->out.reply.valid && !rig->out.reply.accepted)
      ADD_FAILURE() << "step " << steps << " refused: " << refusal_name(rig->out.reply.refusal);
  };
  g_allocations = 0;
  g_counting = true;
  for (int k = 0; k < 3; ++k) step();
  step(CommandType::kEnable);
  for (int k = 0; k < 5; ++k) step();
  step(CommandType::kMoveTo, V(0.1, 0.05, -0.05));
  for (int k = 0; k < 1500; ++k) step();
  step(CommandType::kRunPaper);
  for (int k = 0; k < 5000; ++k) step();
  step(CommandType::kStop);
  for (int k = 0; k < 1000; ++k) step();
  rig->in.jog.setpoint = V(0.2, 0, 0);
  step(CommandType::kJog);
  for (int k = 0; k < 600; ++k) step();  // no keepalive: stops by itself, hold fault
  step(CommandType::kReset);
  step(CommandType::kRunTable);
  for (int k = 0; k < 1500; ++k) step();
  rig->in.emergency_stop = true;
  step();
  step(CommandType::kReset);  // the e-stop held the joint powered: reset returns to enabled
  while (steps < 10'000) step();
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  // The sequence really went through its motions.
  EXPECT_EQ(rig->out.mode, Mode::kEnabled) << fault_name(rig->out.faults[0].code);
  EXPECT_TRUE(visited[static_cast<int>(Mode::kMoving)]);
  EXPECT_TRUE(visited[static_cast<int>(Mode::kFault)]);
  EXPECT_TRUE(visited[static_cast<int>(Mode::kEnabled)]);
}

}  // namespace
}  // namespace hip::control
