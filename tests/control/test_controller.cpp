// tests/control/test_controller.cpp: the Controller's mode machine and command replies, the
// supervisor's reactions as seen on the drive requests and torques, and a closed-loop sanity
// check against the stand-in plant: computed-torque feedforward plus PID tracks the paper
// trajectory (eq. 36) much better than the same PID alone.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "tests/control/rig.hpp"

namespace hip::control {
namespace {

using test::Rig;
using V = model::Vec3<double>;

ControllerConfig<double> config() {
  return default_controller_config(model::default_parameters<double>());
}

TEST(ControlController, BootConfiguringReadyEnabled) {
  Rig rig(config());
  rig.plant.set_pose(V::Zero());
  rig.inject = [](ControllerInput<double>& in) { in.drives_configured = false; };
  rig.step();
  EXPECT_EQ(rig.out.mode, Mode::kConfiguring);
  rig.step(CommandType::kEnable);
  EXPECT_TRUE(rig.out.reply.valid);
  EXPECT_EQ(rig.out.reply.refusal, Refusal::kNotConfigured);
  rig.run(100);
  EXPECT_EQ(rig.out.mode, Mode::kConfiguring);  // waits for the master, no timeout fault
  EXPECT_EQ(rig.out.fault_count, 0);
  rig.inject = nullptr;
  rig.step();
  EXPECT_EQ(rig.out.mode, Mode::kReady);
  rig.step(CommandType::kEnable);
  EXPECT_TRUE(rig.out.reply.accepted);
  EXPECT_EQ(rig.out.drive[0], DriveRequest::kEnable);
  EXPECT_EQ(rig.out.mode, Mode::kReady);  // pending until the drives report enabled
  rig.step();
  EXPECT_EQ(rig.out.mode, Mode::kEnabled);
  rig.step(CommandType::kDisable);
  EXPECT_EQ(rig.out.mode, Mode::kReady);
  EXPECT_EQ(rig.out.drive[1], DriveRequest::kDisable);
  EXPECT_EQ(rig.out.torque[1], 0.0);
}

TEST(ControlController, IllegalRequestsRefusedWithReason) {
  Rig rig(config());
  rig.run(3);
  rig.step(CommandType::kMoveTo, V(0.1, 0, 0));
  EXPECT_TRUE(rig.out.reply.valid);
  EXPECT_FALSE(rig.out.reply.accepted);
  EXPECT_EQ(rig.out.reply.refusal, Refusal::kNotEnabled);
  rig.step(CommandType::kReset);
  EXPECT_EQ(rig.out.reply.refusal, Refusal::kNotInFault);
  rig.step(CommandType::kEnable);
  rig.run(2);
  ASSERT_EQ(rig.out.mode, Mode::kEnabled);
  rig.step(CommandType::kEnable);
  EXPECT_EQ(rig.out.reply.refusal, Refusal::kAlreadyEnabled);
  rig.step(CommandType::kMoveTo, V(NAN, 0, 0));
  EXPECT_EQ(rig.out.reply.refusal, Refusal::kInvalidArgument);
  rig.step(CommandType::kMoveTo, V(0, 0, 3.0));  // far outside Table 1's ranges
  EXPECT_EQ(rig.out.reply.refusal, Refusal::kOutOfWorkspace);
  rig.step(CommandType::kRunTable);
  EXPECT_EQ(rig.out.reply.refusal, Refusal::kNoTable);
  // A valid move: accepted once validated (a few cycles), then a second motion is refused.
  rig.step(CommandType::kMoveTo, V(0.1, 0.1, 0));
  EXPECT_FALSE(rig.out.reply.valid);  // deferred
  int waited = 0;
  while (!rig.out.motion_reply.valid && waited < 100) {
    rig.step();
    ++waited;
  }
  ASSERT_TRUE(rig.out.motion_reply.valid);
  EXPECT_TRUE(rig.out.motion_reply.accepted);
  EXPECT_EQ(rig.out.mode, Mode::kMoving);
  rig.step(CommandType::kRunPaper);
  EXPECT_EQ(rig.out.reply.refusal, Refusal::kBusy);
  rig.step(CommandType::kDisable);
  EXPECT_EQ(rig.out.reply.refusal, Refusal::kBusy);
  rig.run(3000);
  EXPECT_EQ(rig.out.mode, Mode::kEnabled);  // the move finished by itself
  EXPECT_LT(test::orientation_error(rig.plant.q(), V(0.1, 0.1, 0)), 0.01);
}

TEST(ControlController, EmergencyStopHoldsAndLatchesUntilReset) {
  Rig rig(config());
  rig.bring_up();
  ASSERT_EQ(rig.out.mode, Mode::kEnabled);
  rig.in.emergency_stop = true;
  rig.step();
  EXPECT_EQ(rig.out.mode, Mode::kFault);  // the same cycle
  EXPECT_TRUE(rig.out.new_fault);
  EXPECT_EQ(rig.out.faults[0].code, FaultCode::kEmergencyStop);
  EXPECT_EQ(rig.out.reaction, FaultReaction::kHold);
  // The hold: the drives stay enabled and hold the pose against gravity (fault_codes.hpp).
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(rig.out.drive[static_cast<std::size_t>(i)], DriveRequest::kEnable);
  const V q0 = rig.plant.q();
  rig.run(500);
  EXPECT_EQ(rig.out.mode, Mode::kFault);  // never by itself
  // Measured 1.16e-3 rad: the stand-in plant still settling from the enable 3 cycles before.
  const double drift = test::orientation_error(rig.plant.q(), q0);
  std::printf("[ControlController] e-stop hold: pose moved %.3g rad in 0.5 s\n", drift);
  EXPECT_LT(drift, 1.5e-3);
  rig.step(CommandType::kMoveTo, V(0.1, 0, 0));
  EXPECT_EQ(rig.out.reply.refusal, Refusal::kFaultActive);
  rig.step(CommandType::kReset);
  EXPECT_TRUE(rig.out.reply.accepted);
  EXPECT_EQ(rig.out.mode, Mode::kEnabled);  // the drives never left Operation enabled
  EXPECT_EQ(rig.out.fault_count, 0);
}

TEST(ControlController, DriveFaultAndLostFeedbackReactOnTheDrives) {
  Rig rig(config());
  rig.bring_up();
  rig.inject = [](ControllerInput<double>& in) { in.axis[1].emcy_code = 0x2310; };
  rig.step();
  EXPECT_EQ(rig.out.mode, Mode::kFault);
  EXPECT_EQ(rig.out.faults[0].code, FaultCode::kDriveEmcy);
  EXPECT_EQ(rig.out.faults[0].axis, 1);
  EXPECT_EQ(rig.out.drive[0], DriveRequest::kDisable);
  rig.inject = nullptr;
  rig.step(CommandType::kReset);
  rig.step(CommandType::kEnable);
  rig.run(2);
  ASSERT_EQ(rig.out.mode, Mode::kEnabled);
  int n = 0;
  rig.inject = [](ControllerInput<double>& in) { in.axis[2].fresh = false; };
  while (rig.out.mode != Mode::kFault && n < 50) {
    rig.step();
    ++n;
  }
  EXPECT_EQ(n, rig.ctl.config().supervisor.tpdo_missing_cycles);
  EXPECT_EQ(rig.out.faults[0].code, FaultCode::kFeedbackMissing);
}

TEST(ControlController, JogStopsByItselfWhenKeepaliveStops) {
  Rig rig(config());
  rig.bring_up();
  rig.in.command = {};
  rig.inject = [](ControllerInput<double>& in) {
    if (in.command.type == CommandType::kJog) in.command.jog_frame = JogFrame::kPlatform;
    in.jog.setpoint = V(0.3, 0, 0);
  };
  rig.step(CommandType::kJog);
  ASSERT_TRUE(rig.out.reply.accepted);
  for (int k = 0; k < 150; ++k) {  // keepalive every 50 ms
    rig.in.jog.keepalive = (k % 50) == 0;
    rig.step();
  }
  EXPECT_EQ(rig.out.mode, Mode::kMoving);
  EXPECT_GT(rig.ctl.desired().qdot[0], 0.29);
  // The host goes quiet: after keepalive_timeout the jog faults with the hold reaction and
  // ramps to rest; the drives stay enabled and hold.
  int k = 0;
  while (rig.out.mode != Mode::kFault && k < 1000) {
    rig.step();
    ++k;
  }
  EXPECT_EQ(rig.out.faults[0].code, FaultCode::kHostKeepaliveLost);
  // The last keepalive came 49 cycles before the loop ended; the timeout is 200 ms.
  EXPECT_NEAR(k, 200 - 49 + 1, 1);
  EXPECT_EQ(rig.out.reaction, FaultReaction::kHold);
  rig.run(400);
  EXPECT_EQ(rig.ctl.desired().qdot.norm(), 0.0);
  EXPECT_EQ(rig.out.drive[0], DriveRequest::kEnable);
  const V held = rig.plant.q();
  rig.run(300);
  EXPECT_LT((rig.plant.q() - held).norm(), 2e-3);
  rig.step(CommandType::kReset);  // a hold-only fault resets back to enabled
  EXPECT_EQ(rig.out.mode, Mode::kEnabled);
}

TEST(ControlController, JogBrakesBeforeTheWorkspaceLimit) {
  Rig rig(config());
  rig.bring_up();
  rig.inject = [](ControllerInput<double>& in) { in.jog.setpoint = V(0.6, 0, 0); };
  rig.step(CommandType::kJog);
  ASSERT_TRUE(rig.out.reply.accepted);
  const double alpha_max = model::WorkspaceLimits<double>{}.alpha_max;  // 40 deg internal rotation
  double peak_alpha = 0;
  for (int k = 0; k < 3000; ++k) {
    rig.in.jog.keepalive = (k % 50) == 0;
    rig.step();
    ASSERT_NE(rig.out.mode, Mode::kFault) << fault_name(rig.out.faults[0].code);
    peak_alpha = std::max(peak_alpha, rig.out.q_estimate[0]);
  }
  EXPECT_EQ(rig.out.mode, Mode::kMoving);  // still jogging, held at the boundary
  EXPECT_LT(peak_alpha, alpha_max);
  EXPECT_GT(peak_alpha, alpha_max - 0.05);  // and it got there
  EXPECT_LT(std::abs(rig.ctl.desired().qdot[0]), 1e-9);
  // Jogging back out of the boundary is allowed.
  rig.inject = [](ControllerInput<double>& in) { in.jog.setpoint = V(-0.3, 0, 0); };
  for (int k = 0; k < 500; ++k) {
    rig.in.jog.keepalive = (k % 50) == 0;
    rig.step();
  }
  EXPECT_LT(rig.ctl.desired().qdot[0], -0.29);
}

// The MCU's instantiation: Controller<float> fed the inputs of a closed-loop double run follows
// the same mode sequence without a fault and commands nearly the same torques.
TEST(ControlController, FloatControllerMatchesDouble) {
  const auto cfg = config();
  Rig rig(cfg);
  ControllerInput<double> last;
  rig.inject = [&](ControllerInput<double>& in) { last = in; };
  auto fctl = std::make_unique<Controller<float, 256>>(
      default_controller_config(model::default_parameters<float>()));
  ControllerOutput<float> fout;
  double worst = 0;
  for (int k = 0; k < 9000; ++k) {
    rig.step(k == 3 ? CommandType::kEnable : k == 10 ? CommandType::kRunPaper : CommandType::kNone);
    fctl->step(test::convert_input<float>(last), fout);
    ASSERT_EQ(fout.mode, rig.out.mode) << "cycle " << k;
    for (std::size_t i = 0; i < 3; ++i)
      worst = std::max(worst, std::abs(double(fout.torque[i]) - rig.out.torque[i]));
  }
  EXPECT_EQ(fout.fault_count, 0);
  EXPECT_EQ(fout.telemetry.phase, rig.out.telemetry.phase);
  EXPECT_NE(fout.telemetry.phase, MotionPhase::kIdle);
  std::printf("[ControlController] float vs double torque, worst difference %.2e N*m\n", worst);
  EXPECT_LT(worst, 0.05 * cfg.torque_limit);
}

struct Tracking {
  double rms = 0, max = 0;
  double peak_torque = 0;
};

Tracking track_paper(bool feedforward, double plant_mass_scale,
                     const model::Parameters<double>& p) {
  auto cfg = default_controller_config(p);
  cfg.feedforward = feedforward;
  Rig rig(cfg, plant_mass_scale);
  rig.bring_up();
  rig.step(CommandType::kRunPaper);
  Tracking tr;
  double sum = 0;
  int n = 0;
  for (int k = 0; k < 20000; ++k) {
    rig.step();
    if (rig.out.telemetry.phase == MotionPhase::kMain) {
      const double e = test::orientation_error(rig.ctl.desired().q, rig.q_at_sample);
      sum += e * e;
      ++n;
      tr.max = std::max(tr.max, e);
      for (double t : rig.out.torque) tr.peak_torque = std::max(tr.peak_torque, std::abs(t));
    }
    if (rig.out.mode == Mode::kEnabled && n > 0) break;
    if (rig.out.mode == Mode::kFault) break;
  }
  EXPECT_EQ(rig.out.mode, Mode::kEnabled) << fault_name(rig.out.faults[0].code);
  EXPECT_GT(n, 7900);  // the whole 8 s of eq. 36 ran
  tr.rms = std::sqrt(sum / std::max(n, 1));
  return tr;
}

TEST(ControlController, ClosedLoopFeedforwardBeatsPidAlone) {
  const auto p = model::default_parameters<double>();
  const Tracking ff = track_paper(true, 1.0, p);
  const Tracking pid = track_paper(false, 1.0, p);
  const Tracking ff_heavy = track_paper(true, 1.2, p);
  std::printf(
      "[ControlController] paper trajectory, stand-in plant, default parameters:\n"
      "  ff+PID   rms %.4f deg max %.4f deg peak torque %.4f N*m\n"
      "  PID only rms %.4f deg max %.4f deg (ratio %.1f)\n"
      "  ff+PID, plant masses +20 %%: rms %.4f deg max %.4f deg\n",
      ff.rms * 180 / M_PI, ff.max * 180 / M_PI, ff.peak_torque, pid.rms * 180 / M_PI,
      pid.max * 180 / M_PI, pid.rms / ff.rms, ff_heavy.rms * 180 / M_PI, ff_heavy.max * 180 / M_PI);
  EXPECT_GT(pid.rms, 5.0 * ff.rms);
  EXPECT_LT(ff_heavy.rms, 0.5 * pid.rms);
}

// The leg payload (2 kg, 0.1 m below O) with the 12:1 gearhead the model's sizing picks.
TEST(ControlController, ClosedLoopLegPayloadWithGearhead) {
  const auto p = model::leg_payload_parameters<double>();
  const Tracking ff = track_paper(true, 1.0, p);
  const Tracking pid = track_paper(false, 1.0, p);
  std::printf(
      "[ControlController] paper trajectory, leg payload, gear %.0f:1:\n"
      "  ff+PID   rms %.4f deg max %.4f deg peak motor torque %.4f N*m\n"
      "  PID only rms %.4f deg max %.4f deg (ratio %.1f)\n",
      p.drive[0].gear_ratio, ff.rms * 180 / M_PI, ff.max * 180 / M_PI, ff.peak_torque,
      pid.rms * 180 / M_PI, pid.max * 180 / M_PI, pid.rms / ff.rms);
  EXPECT_GT(pid.rms, 5.0 * ff.rms);
  EXPECT_LT(ff.peak_torque, p.motor.nominal_torque);  // the sizing's claim, closed loop
}

}  // namespace
}  // namespace hip::control
