// sim/runner/firmware_node.cpp: see firmware_node.hpp.
#include "sim/runner/firmware_node.hpp"

namespace hip::sim::runner {

namespace {

control::DriveStatus status_of(canopen::cia402::State s) {
  using canopen::cia402::State;
  switch (s) {
    case State::kOperationEnabled: return control::DriveStatus::kEnabled;
    case State::kQuickStopActive: return control::DriveStatus::kQuickStop;
    case State::kFaultReactionActive:
    case State::kFault: return control::DriveStatus::kFault;
    case State::kSwitchOnDisabled:
    case State::kReadyToSwitchOn:
    case State::kSwitchedOn: return control::DriveStatus::kDisabled;
    default: return control::DriveStatus::kUnknown;
  }
}

}  // namespace

canopen::MasterConfig master_config_for(const model::Parameters<double>& p) {
  canopen::MasterConfig c{};
  c.drive_count = 3;
  for (std::size_t i = 0; i < 3; ++i) {
    c.drives[i].node = static_cast<canopen::NodeId>(i + 1);
    c.drives[i].units.gear_ratio = p.drive[i].gear_ratio;
    c.drives[i].units.zero_offset = 0;
  }
  c.drive_params.encoder_pulses = static_cast<std::uint32_t>(p.encoder.counts_per_turn / 4);
  c.drive_params.current_limit_mA = static_cast<std::uint32_t>(p.current_limit * 1000.0 + 0.5);
  return c;
}

FirmwareNode::FirmwareNode(hal::CanBus& bus, const canopen::MasterConfig& master_config,
                           const control::ControllerConfig<double>& controller_config)
    : master_(bus, master_config), controller_(controller_config) {
  for (std::size_t i = 0; i < 3; ++i) gear_[i] = master_config.drives[i].units.gear_ratio;
}

void FirmwareNode::command(control::CommandType type, const Eigen::Vector3d& target,
                           control::JogFrame frame) {
  pending_ = control::HostCommand<double>{};
  pending_.type = type;
  pending_.id = next_id_++;
  pending_.target = target;
  pending_.jog_frame = frame;
}

void FirmwareNode::begin_cycle(hal::Nanos now) {
  sync_time_ = now;
  master_.begin_cycle(now);
}

void FirmwareNode::finish_cycle(hal::Nanos now) {
  master_.collect(now, now);
  ++cycles_;
  in_.now = sync_time_;
  in_.drives_configured = master_.operational();
  for (std::size_t i = 0; i < 3; ++i) {
    const canopen::DriveFeedback& fb = master_.feedback(i);
    control::AxisFeedback<double>& a = in_.axis[i];
    a.theta = fb.theta;
    a.fresh = fb.fresh;
    a.drive = status_of(fb.state);
    a.statusword = fb.statusword;
    a.emcy_code = fb.last_emcy;
    a.heartbeat_ok = !fb.heartbeat_lost;
    a.current_valid = false;
  }
  in_.command = pending_;
  pending_ = control::HostCommand<double>{};
  in_.jog = jog_;
  in_.emergency_stop = estop_;
  in_.overrun = overrun_;
  // Virtual time: the cycle takes no time, so the timing input stays at the nominal period.
  in_.timing = control::TimingInput{};
  in_.timing.period_ns = controller_.config().period;
  controller_.step(in_, out_);
  if (out_.reply.valid) last_reply_ = out_.reply;
  if (out_.motion_reply.valid) last_motion_reply_ = out_.motion_reply;
  std::array<double, 3> tau{};
  for (std::size_t i = 0; i < 3; ++i) {
    apply_request(i, out_.drive[i], now);
    tau[i] = (overriding_ ? override_[i] : out_.torque[i]) * gear_[i];  // motor shaft -> link side (units.hpp)
  }
  master_.set_targets(tau);
  master_.end_cycle(now);
}

void FirmwareNode::apply_request(std::size_t i, control::DriveRequest r, hal::Nanos now) {
  if (requested_valid_[i] && requested_[i] == r) return;
  if (!master_.operational()) return;  // goals mean nothing before NMT start
  requested_[i] = r;
  requested_valid_[i] = true;
  canopen::Cia402Drive& d = master_.drive(i);
  switch (r) {
    case control::DriveRequest::kEnable: d.enable(now); break;
    case control::DriveRequest::kDisable: d.disable_voltage(now); break;
    case control::DriveRequest::kQuickStop: d.quick_stop(now); break;
    case control::DriveRequest::kFaultReset:
      d.fault_reset(now);
      d.disable_voltage(now);
      break;
  }
}

}  // namespace hip::sim::runner
