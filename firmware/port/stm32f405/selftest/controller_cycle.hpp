// firmware/port/stm32f405/selftest/controller_cycle.hpp: the real control cycle under test: the
// application's hip::control::Controller (firmware/control/controller.hpp) with its default
// configuration, bound the way the application binds it, minus the CAN edge that QEMU lacks:
//   - feedback: every axis fresh every cycle with the plant's theta, heartbeats fine, the
//     drives' CiA 402 state following the controller's request one cycle later (what an EPOS4
//     does in a few ms; here immediately, so the run stays short);
//   - host commands, one script: enable as soon as the controller is ready, then run the paper's
//     motion (approach + eq. 36) once enabled.
// The controller's motor torques drive the plant; theta_d comes from its telemetry.
#pragma once

#include <array>
#include <cstdint>

#include "firmware/control/controller.hpp"
#include "firmware/control/default_config.hpp"
#include "firmware/model/default_parameters.hpp"
#include "firmware/port/stm32f405/selftest/cycle_io.hpp"

namespace hip::port::selftest {

template <typename S>
class ControllerCycle {
 public:
  ControllerCycle()
      : controller_(control::default_controller_config<S>(model::default_parameters<S>())) {}

  void reset(const Vec3<S>&) {
    drive_.fill(control::DriveStatus::kDisabled);
    enable_sent_ = false;
    run_sent_ = false;
  }

  CycleOutput<S> step(const CycleInput<S>& in) {
    control::ControllerInput<S> ci;
    ci.now =
        static_cast<control::Nanos>(in.step) * static_cast<control::Nanos>(kCyclePeriodS * 1e9);
    ci.drives_configured = true;
    for (std::size_t i = 0; i < 3; ++i) {
      auto& a = ci.axis[i];
      a.theta = in.theta(static_cast<int>(i));
      a.fresh = true;
      a.drive = drive_[i];
      a.heartbeat_ok = true;
    }
    const control::Mode mode = controller_.mode();
    if (mode == control::Mode::kReady && !enable_sent_) {
      ci.command.type = control::CommandType::kEnable;
      ci.command.id = 1;
      enable_sent_ = true;
    } else if (mode == control::Mode::kEnabled && !run_sent_) {
      ci.command.type = control::CommandType::kRunPaper;
      ci.command.id = 2;
      run_sent_ = true;
    }
    controller_.step(ci, out_);
    for (std::size_t i = 0; i < 3; ++i) drive_[i] = drive_state_after(out_.drive[i]);

    CycleOutput<S> out;
    const auto& t = out_.telemetry;
    for (int i = 0; i < 3; ++i) {
      const auto k = static_cast<std::size_t>(i);
      out.tau(i) = out_.torque[k];
      out.theta_d(i) = t.theta_desired[k];
    }
    out.status =
        out_.mode == control::Mode::kFault ? CycleStatus::kControllerFault : CycleStatus::kOk;
    return out;
  }

  control::Mode mode() const { return controller_.mode(); }

 private:
  static control::DriveStatus drive_state_after(control::DriveRequest r) {
    switch (r) {
      case control::DriveRequest::kEnable:
        return control::DriveStatus::kEnabled;
      case control::DriveRequest::kQuickStop:
        return control::DriveStatus::kQuickStop;
      case control::DriveRequest::kDisable:
      case control::DriveRequest::kFaultReset:
        break;
    }
    return control::DriveStatus::kDisabled;
  }

  control::Controller<S> controller_;
  control::ControllerOutput<S> out_{};
  std::array<control::DriveStatus, 3> drive_{};
  bool enable_sent_ = false;
  bool run_sent_ = false;
};

}  // namespace hip::port::selftest
