// sim/runner/firmware_node.hpp: the controller node as the lockstep runner drives it: the
// firmware's CANopen master (firmware/canopen) and control core (firmware/control) bound
// together for one 1 kHz cycle in two phases, so that a single thread can interleave it with
// the bus, the drives and the plant under virtual time (DESIGN.md section 2):
//
//   begin_cycle(now)    at t = k * period: late frames drained, SYNC sent (master.begin_cycle)
//   ... the runner lets the bus deliver, the drives answer and the plant move ...
//   finish_cycle(now)   at the collect deadline: TPDOs collected, ControllerInput filled,
//                       Controller::step, drive requests -> CiA 402 goals, torques -> RPDOs,
//                       then the non-cyclic work (master.end_cycle)
// The control step's `now` is the cycle's SYNC time: the drives latch their encoders at SYNC,
// so the desired state is compared with the measurement at the instant it was taken.
//
// Why here and not firmware/app: the application's ControllerNode (host protocol included) was
// not available when the runner was written; this binding uses only the firmware's public
// APIs and injects host commands directly (command(), emergency_stop(), jog()), which is what
// the host protocol decodes to. Units at the seam: the controller's torques are motor-shaft
// N*m, the master takes link-side N*m (units.hpp), so they are multiplied by the gear ratio.
#pragma once

#include <array>
#include <cstdint>

#include "firmware/canopen/canopen_master.hpp"
#include "firmware/control/controller.hpp"
#include "hal/can.hpp"

namespace hip::sim::runner {

using Controller = control::Controller<double, 1024>;

class FirmwareNode {
 public:
  FirmwareNode(hal::CanBus& bus, const canopen::MasterConfig& master_config,
               const control::ControllerConfig<double>& controller_config);

  void start(hal::Nanos now) { master_.start(now); }
  void begin_cycle(hal::Nanos now);
  void finish_cycle(hal::Nanos now);

  // Host inputs for the next finish_cycle (one command per cycle; the last one set wins).
  void command(control::CommandType type, const Eigen::Vector3d& target = Eigen::Vector3d::Zero(),
               control::JogFrame frame = control::JogFrame::kPlatform);
  void emergency_stop(bool active) { estop_ = active; }
  // A jog setpoint; `keepalive` false models the host's frames no longer arriving.
  void jog(const Eigen::Vector3d& setpoint, bool keepalive) {
    jog_.setpoint = setpoint;
    jog_.keepalive = keepalive;
  }
  void report_overrun(bool overrun) { overrun_ = overrun; }
  // Bench/test access to the CANopen edge: while set, these motor-shaft torques (N*m) go to the
  // drives instead of the controller's (the controller still runs and requests the CiA 402 states).
  void override_torque(const std::array<double, 3>& tau) { override_ = tau, overriding_ = true; }
  void clear_override() { overriding_ = false; }

  const canopen::CanopenMaster& master() const { return master_; }
  canopen::CanopenMaster& master() { return master_; }
  const Controller& controller() const { return controller_; }
  const control::ControllerOutput<double>& output() const { return out_; }
  const control::ControllerInput<double>& input() const { return in_; }
  // Replies seen so far (the last one of each kind).
  const control::CommandReply& last_reply() const { return last_reply_; }
  const control::CommandReply& last_motion_reply() const { return last_motion_reply_; }
  std::uint64_t cycles() const { return cycles_; }

 private:
  void apply_request(std::size_t i, control::DriveRequest r, hal::Nanos now);

  canopen::CanopenMaster master_;
  Controller controller_;
  std::array<double, 3> gear_{};
  control::ControllerInput<double> in_{};
  control::ControllerOutput<double> out_{};
  control::HostCommand<double> pending_{};
  control::JogInput<double> jog_{};
  bool estop_ = false;
  bool overrun_ = false;
  bool overriding_ = false;
  std::array<double, 3> override_{};
  std::array<control::DriveRequest, 3> requested_{};
  std::array<bool, 3> requested_valid_{};
  control::CommandReply last_reply_{}, last_motion_reply_{};
  std::uint16_t next_id_ = 1;
  std::uint64_t cycles_ = 0;
  hal::Nanos sync_time_ = 0;
};

// The master configuration that matches a parameter set (gear ratios; counts per turn and the
// rated torque come from the drive configuration, canopen_master.hpp).
canopen::MasterConfig master_config_for(const model::Parameters<double>& p);

}  // namespace hip::sim::runner
