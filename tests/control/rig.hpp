// tests/control/rig.hpp: a Controller in lockstep with the stand-in plant, 1 ms per step, with
// hooks to inject faults into the inputs (tests only).
#pragma once

#include <functional>

#include "firmware/control/controller.hpp"
#include "firmware/control/default_config.hpp"
#include "firmware/model/default_parameters.hpp"
#include "firmware/model/orientation_error.hpp"
#include "firmware/model/rotation.hpp"
#include "tests/control/stand_in_plant.hpp"

namespace hip::control::test {

struct Rig {
  using Ctl = Controller<double, 256>;
  explicit Rig(const ControllerConfig<double>& cfg, double plant_mass_scale = 1.0)
      : ctl(cfg), plant(cfg.parameters, plant_mass_scale) {}

  Ctl ctl;
  StandInPlant plant;
  ControllerInput<double> in{};
  ControllerOutput<double> out{};
  std::int64_t now = 0;
  bool drives_enabled = false;
  std::array<double, 3> applied{};
  model::Vec3<double> q_at_sample =
      model::Vec3<double>::Zero();  // true q when theta was sampled  // the emulated drives follow
                                    // the requests instantly
  std::function<void(ControllerInput<double>&)> inject;

  void step(CommandType cmd = CommandType::kNone,
            const model::Vec3<double>& target = model::Vec3<double>::Zero()) {
    plant.feedback(in, drives_enabled);
    q_at_sample = plant.q();
    in.now = now;
    in.command = HostCommand<double>{};
    in.command.type = cmd;
    in.command.target = target;
    in.command.id = static_cast<std::uint16_t>(now / 1'000'000);
    if (inject) inject(in);
    ctl.step(in, out);
    drives_enabled = out.drive[0] == DriveRequest::kEnable;
    // The drives apply the RPDO at the next SYNC: this cycle still runs on the last torque.
    std::array<double, 3> tau{};
    if (drives_enabled) tau = applied;
    applied = out.torque;
    if (out.drive[0] == DriveRequest::kQuickStop) plant.brake();  // quick stop holds at rest
    plant.advance(tau, 1e-3);
    now += 1'000'000;
    in.emergency_stop = false;
    in.jog.keepalive = false;
  }
  void run(int n) {
    for (int k = 0; k < n; ++k) step();
  }
  // boot -> configuring -> ready -> enabled.
  void bring_up() {
    run(3);
    step(CommandType::kEnable);
    run(3);
  }
};

// The same input in another scalar type (to replay a recorded run to Controller<float>).
template <typename S>
ControllerInput<S> convert_input(const ControllerInput<double>& in) {
  ControllerInput<S> o;
  o.now = in.now;
  o.drives_configured = in.drives_configured;
  for (std::size_t i = 0; i < 3; ++i) {
    const auto& a = in.axis[i];
    auto& b = o.axis[i];
    b.theta = S(a.theta);
    b.fresh = a.fresh;
    b.drive = a.drive;
    b.statusword = a.statusword;
    b.emcy_code = a.emcy_code;
    b.heartbeat_ok = a.heartbeat_ok;
  }
  o.command.type = in.command.type;
  o.command.id = in.command.id;
  o.command.target = in.command.target.cast<S>();
  o.emergency_stop = in.emergency_stop;
  o.overrun = in.overrun;
  o.timing = in.timing;
  return o;
}

using model::orientation_error;  // rad, between R(q_a) and R(q_b)

}  // namespace hip::control::test
