// sim/runner/lockstep_host.hpp: the host's side of the lockstep runs. The runner drives the real
// firmware/app ControllerNode (the firmware a user flashes, minus its port), so a test or a run
// commands it the way hipctl does: with host-protocol frames (firmware/app/host_protocol.hpp),
// here handed to the node as local host frames (ControllerNode::local_host_frame), which the node
// decodes in its host stage exactly like frames received from the bus (its replies and status
// frames still go out on the bus).
//
// Latency that follows from the firmware's design (controller_node.hpp): host frames are decoded
// in the host stage, after the control step, so a command given between two cycles reaches the
// control core in the second of them; the cycle-overrun input (report_overrun) goes in as missed
// ticks at begin_cycle and reaches the core one cycle later (TimingInput is one cycle late).
//
// Jog: jog(setpoint, keepalive = true) streams one HostJog frame per cycle (the host's setpoint
// and keepalive stream); keepalive = false stops the stream, as when the host's frames stop.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "firmware/app/controller_node.hpp"
#include "firmware/control/controller_io.hpp"

namespace hip::sim::runner {

class LockstepHost {
 public:
  explicit LockstepHost(app::ControllerNode& node) : node_(node) {}

  // One host command (queued in the node like a received frame). kMoveTo: target = q (rad);
  // kJog: target = the first setpoint (rad/s), in `frame`. Throws std::invalid_argument for kNone.
  void command(control::CommandType type, const Eigen::Vector3d& target = Eigen::Vector3d::Zero(),
               control::JogFrame frame = control::JogFrame::kPlatform);
  // An edge to true sends the emergency-stop command (the controller latches the fault).
  void emergency_stop(bool active);
  void jog(const Eigen::Vector3d& setpoint, bool keepalive) {
    jog_setpoint_ = setpoint;
    jog_streaming_ = keepalive;
  }
  void report_overrun(bool overrun) { overrun_ = overrun; }

  // The runner's hooks around the node's cycle.
  std::uint32_t missed_ticks() const noexcept { return overrun_ ? 1u : 0u; }
  void before_finish();  // the jog stream's frame of this cycle
  void after_finish() {  // the replies the control core gave this cycle
    const auto& out = node_.output();
    if (out.reply.valid) last_reply_ = out.reply;
    if (out.motion_reply.valid) last_motion_reply_ = out.motion_reply;
  }

  // The last reply of each kind the control core gave (also sent on the bus as HostReply).
  const control::CommandReply& last_reply() const noexcept { return last_reply_; }
  const control::CommandReply& last_motion_reply() const noexcept { return last_motion_reply_; }
  std::uint64_t frames_refused() const noexcept { return refused_; }

 private:
  void send_jog(const Eigen::Vector3d& rates, control::JogFrame frame);
  void push(const hal::CanFrame& f) {
    if (!node_.local_host_frame(f)) ++refused_;
  }

  app::ControllerNode& node_;
  std::uint8_t seq_ = 0;
  bool estop_ = false;
  bool overrun_ = false;
  bool jog_streaming_ = false;
  Eigen::Vector3d jog_setpoint_ = Eigen::Vector3d::Zero();
  control::JogFrame jog_frame_ = control::JogFrame::kPlatform;
  control::CommandReply last_reply_{}, last_motion_reply_{};
  std::uint64_t refused_ = 0;
};

}  // namespace hip::sim::runner
