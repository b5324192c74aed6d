// host_tools/hipctl/controller_status.cpp: see controller_status.hpp.
#include "host_tools/hipctl/controller_status.hpp"

#include <fmt/core.h>

#include "firmware/app/host_protocol.hpp"
#include "firmware/control/controller_io.hpp"
#include "firmware/control/fault_codes.hpp"
#include "firmware/control/mode_machine.hpp"

namespace hip::tools {

namespace {
namespace host = app::host;

namespace id = host::id;
using host::signal;  // a signal named at compile time: a name the table lacks fails the build
double phys(const hal::CanFrame& f, const host::Signal& s) { return host::read_physical(f, s); }
}  // namespace

unsigned ControllerStatus::apply(const hal::CanFrame& f) {
  if (f.extended || f.rtr) return 0;
  const host::Message* m = host::find_message(f.id);
  if (!m || f.len != m->length) return 0;
  unsigned bit = 0;
  switch (f.id) {
    case host::id::kStatusMode:
      mode = static_cast<unsigned>(phys(f, signal(id::kStatusMode, "mode")));
      fault_axis = static_cast<unsigned>(phys(f, signal(id::kStatusMode, "fault_axis")));
      fault_code = static_cast<unsigned>(phys(f, signal(id::kStatusMode, "fault_code")));
      drive_flags = static_cast<unsigned>(phys(f, signal(id::kStatusMode, "drive_flags")));
      fault_count = static_cast<unsigned>(phys(f, signal(id::kStatusMode, "fault_count")));
      cycle = static_cast<unsigned>(phys(f, signal(id::kStatusMode, "cycle")));
      bit = 1;
      break;
    case host::id::kStatusPose:
      q = {phys(f, signal(id::kStatusPose, "alpha")), phys(f, signal(id::kStatusPose, "beta")),
           phys(f, signal(id::kStatusPose, "gamma"))};
      tracking_error = phys(f, signal(id::kStatusPose, "tracking_error"));
      bit = 2;
      break;
    case host::id::kStatusTheta:
      theta = {phys(f, signal(id::kStatusTheta, "theta1")),
               phys(f, signal(id::kStatusTheta, "theta2")),
               phys(f, signal(id::kStatusTheta, "theta3"))};
      progress = phys(f, signal(id::kStatusTheta, "progress"));
      bit = 4;
      break;
    case host::id::kStatusTorque:
      torque = {phys(f, signal(id::kStatusTorque, "torque1")),
                phys(f, signal(id::kStatusTorque, "torque2")),
                phys(f, signal(id::kStatusTorque, "torque3"))};
      bus_load = phys(f, signal(id::kStatusTorque, "bus_load"));
      bit = 8;
      break;
    case host::id::kStatusTiming:
      compute_mean = phys(f, signal(id::kStatusTiming, "compute_mean"));
      compute_max = phys(f, signal(id::kStatusTiming, "compute_max"));
      jitter_p99 = phys(f, signal(id::kStatusTiming, "jitter_p99"));
      deadline_misses =
          static_cast<unsigned>(phys(f, signal(id::kStatusTiming, "deadline_misses")));
      bit = 16;
      break;
    case host::id::kStatusLink:
      wire_map_version = host::read_raw(f, signal(id::kStatusLink, "wire_map_version"));
      last_seq = host::read_raw(f, signal(id::kStatusLink, "last_seq"));
      bad_check = host::read_raw(f, signal(id::kStatusLink, "bad_check"));
      duplicate_seq = host::read_raw(f, signal(id::kStatusLink, "duplicate_seq"));
      wrong_dlc = host::read_raw(f, signal(id::kStatusLink, "wrong_dlc"));
      bit = kLink;
      break;
    case host::id::kStatusRefusals:
      unknown_id = host::read_raw(f, signal(id::kStatusRefusals, "unknown_id"));
      remote = host::read_raw(f, signal(id::kStatusRefusals, "remote"));
      extended = host::read_raw(f, signal(id::kStatusRefusals, "extended"));
      stray_pieces = host::read_raw(f, signal(id::kStatusRefusals, "stray_pieces"));
      bit = 64;
      break;
    case host::id::kStatusDrives:
      drive_state = {static_cast<unsigned>(phys(f, signal(id::kStatusDrives, "drive1"))),
                     static_cast<unsigned>(phys(f, signal(id::kStatusDrives, "drive2"))),
                     static_cast<unsigned>(phys(f, signal(id::kStatusDrives, "drive3")))};
      recovery = static_cast<unsigned>(phys(f, signal(id::kStatusDrives, "recovery")));
      singularity = static_cast<unsigned>(phys(f, signal(id::kStatusDrives, "singularity")));
      singularity_margin = phys(f, signal(id::kStatusDrives, "singularity_margin"));
      unpowered_motion =
          static_cast<unsigned>(phys(f, signal(id::kStatusDrives, "unpowered_motion")));
      bit = kDrives;
      break;
    case host::id::kStatusHoming: {
      const auto axis = static_cast<unsigned>(phys(f, signal(id::kStatusHoming, "axis")));
      if (axis > 2) return 0;
      homing_state[axis] = static_cast<unsigned>(phys(f, signal(id::kStatusHoming, "state")));
      zero_offset[axis] =
          static_cast<std::int32_t>(host::read_raw(f, signal(id::kStatusHoming, "zero_offset")));
      homing_time[axis] = phys(f, signal(id::kStatusHoming, "time"));
      homing_seen |= 1u << axis;
      bit = kHoming;
      break;
    }
    default:
      return 0;
  }
  seen |= bit;
  return bit;
}

std::string ControllerStatus::mode_name() const {
  return std::string(control::mode_name(static_cast<control::Mode>(mode)));
}

std::string ControllerStatus::fault_name() const {
  if (fault_code >= control::kFaultCodeCount) return "unknown fault " + std::to_string(fault_code);
  return std::string(control::fault_name(static_cast<control::FaultCode>(fault_code)));
}

namespace {
std::string state_name(unsigned state) {
  switch (static_cast<control::DriveStatus>(state & 0x0Fu)) {
    case control::DriveStatus::kUnknown:
      return "no statusword";
    case control::DriveStatus::kDisabled:
      return "disabled (power off)";
    case control::DriveStatus::kEnabled:
      return "enabled";
    case control::DriveStatus::kQuickStop:
      return "quick stop (powered, holding)";
    case control::DriveStatus::kFault:
      return "fault";
  }
  return "unknown state " + std::to_string(state & 0x0Fu);
}
}  // namespace

std::string ControllerStatus::drive_text(int i) const {
  const unsigned d = drive_state[static_cast<std::size_t>(i)];
  if (d & host::kDriveHeartbeatLost)
    return "not answering (heartbeat lost; last heard: " + state_name(d) + ")";
  return state_name(d);
}

std::string ControllerStatus::recovery_text() const {
  if (recovery == 0) return "no";
  const std::string cause =
      recovery < control::kFaultCodeCount
          ? std::string(control::fault_name(static_cast<control::FaultCode>(recovery)))
          : "unknown fault " + std::to_string(recovery);
  return "motor space (" + cause + "): jog one motor at a time until the pose is valid";
}

std::string ControllerStatus::singularity_text() const {
  const char* type = singularity == 1   ? "type 1 (inverse kinematics, A)"
                     : singularity == 2 ? "type 2 (direct kinematics, det B)"
                                        : "none";
  return fmt::format("{}, margin {:.3f} (0 singular, 1 far)", type, singularity_margin);
}

}  // namespace hip::tools
