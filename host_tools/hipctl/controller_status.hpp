// host_tools/hipctl/controller_status.hpp: the controller's status as the host sees it, folded
// from the host protocol's status frames (firmware/app/host_protocol.hpp: StatusMode, StatusPose,
// StatusTheta, StatusTorque, StatusTiming, StatusDrives, decoded by the table's signals). Used by
// `status`, `record`, `move`, `run` and `jog`.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "firmware/app/host_protocol.hpp"
#include "hal/can.hpp"

namespace hip::tools {

struct ControllerStatus {
  // StatusMode
  unsigned mode = 0;
  unsigned fault_axis = 0;
  unsigned fault_code = 0;
  unsigned drive_flags = 0;
  unsigned fault_count = 0;
  unsigned cycle = 0;
  // StatusPose (rad)
  std::array<double, 3> q{};
  double tracking_error = 0;
  // StatusTheta (rad, s)
  std::array<double, 3> theta{};
  double progress = 0;
  // StatusTorque (N m, %)
  std::array<double, 3> torque{};
  double bus_load = 0;
  // StatusTiming (s)
  double compute_mean = 0, compute_max = 0, jitter_p99 = 0;
  unsigned deadline_misses = 0;
  // StatusDrives
  std::array<unsigned, 3> drive_state{};  // bits 0-3 the CiA 402 state, bit 4 heartbeat lost
  unsigned recovery = 0;                  // the FaultCode recovered from in motor space, 0 none
  unsigned singularity = 0;               // 1 type 1 (inverse), 2 type 2 (direct)
  double singularity_margin = 1;
  unsigned unpowered_motion = 0;  // bit per motor: moved beyond the speed limit unpowered

  // StatusHoming (homing_status.hpp), per axis: state 0 not run, 1 running, 2 done, 3 failed
  std::array<unsigned, 3> homing_state{};
  std::array<std::int32_t, 3> zero_offset{};  // counts at theta = 0 in the drive's counter
  std::array<double, 3> homing_time{};        // s
  unsigned homing_seen = 0;                   // bit per axis whose StatusHoming arrived

  // StatusLink, StatusRefusals: the frames the controller refused before decoding (counters wrap
  // at 65536; host_frame_check.hpp)
  unsigned wire_map_version = 0, last_seq = 0;
  unsigned bad_check = 0, duplicate_seq = 0, wrong_dlc = 0;
  unsigned unknown_id = 0, remote = 0, extended = 0, stray_pieces = 0;

  // bit per message received: 1 mode, 2 pose, 4 theta, 8 torque, 16 timing, 32 link, 64 refusals,
  // 128 drives, 256 homing (only once the home command ran: not in kAll)
  unsigned seen = 0;
  static constexpr unsigned kLink = 32;
  static constexpr unsigned kDrives = 128;
  static constexpr unsigned kHoming = 256;
  static constexpr unsigned kAll = 255;

  // Folds one frame in; returns the bit of the message it was (0: not a status frame).
  unsigned apply(const hal::CanFrame& f);

  std::string mode_name() const;
  std::string fault_name() const;
  bool drive_enabled(int i) const { return (drive_flags >> i) & 1u; }
  bool drive_faulted(int i) const { return (drive_flags >> (3 + i)) & 1u; }
  bool planning() const {
    return (drive_flags & app::host::kFlagPlanning) != 0;
  }  // a motion being planned
  // What is true of drive i: "enabled", "quick stop (powered, holding)", "disabled (power off)",
  // "fault", "no statusword"; with a lost heartbeat "not answering (heartbeat lost; last heard:
  // ...)".
  std::string drive_text(int i) const;
  std::string recovery_text() const;     // "no" or "motor space (CAUSE): jog one motor at a time"
  std::string singularity_text() const;  // "type 2 (direct kinematics, det B), margin 0.043"
  bool recovering() const { return recovery != 0; }
};

}  // namespace hip::tools
