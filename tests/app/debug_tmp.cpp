#include <gtest/gtest.h>
#include <cstdio>
#include "tests/app/node_rig.hpp"
namespace hip::app::test {
TEST(Dbg, Move) {
  NodeRig rig;
  ASSERT_TRUE(rig.start_up());
  rig.command(host::Command::kEnable, 1);
  rig.run(300);
  rig.move(0.05, -0.03, 0.02, 32);
  for (int k = 0; k < 3000; ++k) {
    rig.cycle();
    const auto& t = rig.node().output().telemetry;
    if (k % 100 == 0) std::printf("%d mode %d th %.4f %.4f %.4f thd %.4f %.4f %.4f tau %.4f %.4f %.4f ff %.4f q %.4f %.4f %.4f\n", k, int(t.mode),
      t.theta[0], t.theta[1], t.theta[2], t.theta_desired[0], t.theta_desired[1], t.theta_desired[2], t.torque[0], t.torque[1], t.torque[2], t.torque_feedforward[0],
      t.q_estimate[0], t.q_estimate[1], t.q_estimate[2]);
  }
  auto& g = rig.node().controller().config().gains[0];
  std::printf("kp %g ki %g kd %g cut %g lim %g\n", g.kp, g.ki, g.kd, g.derivative_cutoff_hz, g.integral_limit);
  rig.command(host::Command::kRunTrajectory, 5, 0);
  for (int k = 0; k < 3000; ++k) {
    rig.cycle();
    const auto& t = rig.node().output().telemetry;
    if (k % 100 == 0) std::printf("%d mode %d ph %d faults %d first %d th %.4f %.4f %.4f thd %.4f %.4f %.4f\n", k, int(t.mode), int(t.phase), t.fault_count, int(t.first_fault),
      t.theta[0], t.theta[1], t.theta[2], t.theta_desired[0], t.theta_desired[1], t.theta_desired[2]);
  }
}
}
