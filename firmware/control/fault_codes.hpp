// firmware/control/fault_codes.hpp: the supervisor's faults as a stable numbered enum, each with
// a stable name (telemetry and hipctl print it) and one defined reaction. The numbers are part of
// the host protocol: never renumber, only append (the moteus fw/error.h idea).
//
// Reactions, in increasing severity (the most severe active fault wins):
//   hold       drives stay enabled; the desired motion ramps to rest and the PID holds that pose
//              (used where the mechanism is healthy and dropping it would be worse: jog keepalive);
//   quick_stop the drives get the CiA 402 Quick stop command (EPOS4 605A = 6: ramp, then stay in
//              Quick stop active) and the target torque is 0;
//   disable    the drives get Disable voltage (power stage off) and the target torque is 0.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

namespace hip::control {

enum class FaultReaction : std::uint8_t { kNone = 0, kHold = 1, kQuickStop = 2, kDisable = 3 };

enum class FaultCode : std::uint8_t {
  kNone = 0,
  kEmergencyStop = 1,       // host e-stop command
  kDriveEmcy = 2,           // a drive sent an EMCY with a non-zero error code
  kDriveStatusFault = 3,    // a drive's statusword reports Fault / Fault reaction active
  kDriveHeartbeatLost = 4,  // the master's heartbeat consumer timed out for a drive
  kFeedbackMissing = 5,     // no fresh TPDO from a drive for N consecutive cycles
  kHostKeepaliveLost = 6,   // jog running and the host's keepalive is older than its timeout
  kWorkspaceLimit = 7,      // the estimated pose q left the workspace limits (Table 1 map)
  kSingularity = 8,         // a_margin or b_margin below the configured singularity margin
  kOverspeed = 9,           // |thetadot| above the 30 r/min limit (Table 1)
  kTorqueLimit = 10,        // the demanded torque stayed beyond the torque limit too long
  kCurrentLimit = 11,       // a drive's measured current stayed beyond the current limit
  kCycleOverrun = 12,       // the application reported consecutive cycle overruns
  kKinematicsFailure = 13,  // forward kinematics of the measured theta did not converge
  kDriveLostEnable = 14,    // a drive left Operation enabled while the controller needed it
  kEnableTimeout = 15,      // the drives did not reach Operation enabled in time
  kTrajectoryFailure = 16,  // inverse kinematics of the desired pose failed during a motion
  // Homing (firmware/app/homing_sequence.hpp), all with the drives disabled:
  kHomingTimeout = 17,         // an axis did not attain its home within the axis timeout
  kHomingStopNotFound = 18,    // an axis travelled past where its stop should be (or its index)
  kHomingThresholdEarly = 19,  // the current threshold tripped short of the stop (a load, not it)
  kHomingDriveError = 20,      // the drive reported a homing error (statusword bit 13)
};

inline constexpr std::size_t kFaultCodeCount = 21;

struct FaultInfo {
  FaultCode code;
  std::string_view name;
  FaultReaction reaction;
};

inline constexpr std::array<FaultInfo, kFaultCodeCount> kFaultTable{{
    {FaultCode::kNone, "none", FaultReaction::kNone},
    {FaultCode::kEmergencyStop, "emergency_stop", FaultReaction::kQuickStop},
    {FaultCode::kDriveEmcy, "drive_emcy", FaultReaction::kQuickStop},
    {FaultCode::kDriveStatusFault, "drive_status_fault", FaultReaction::kQuickStop},
    {FaultCode::kDriveHeartbeatLost, "drive_heartbeat_lost", FaultReaction::kQuickStop},
    {FaultCode::kFeedbackMissing, "feedback_missing", FaultReaction::kQuickStop},
    {FaultCode::kHostKeepaliveLost, "host_keepalive_lost", FaultReaction::kHold},
    {FaultCode::kWorkspaceLimit, "workspace_limit", FaultReaction::kQuickStop},
    {FaultCode::kSingularity, "singularity", FaultReaction::kQuickStop},
    {FaultCode::kOverspeed, "overspeed", FaultReaction::kQuickStop},
    {FaultCode::kTorqueLimit, "torque_limit", FaultReaction::kQuickStop},
    {FaultCode::kCurrentLimit, "current_limit", FaultReaction::kDisable},
    {FaultCode::kCycleOverrun, "cycle_overrun", FaultReaction::kQuickStop},
    {FaultCode::kKinematicsFailure, "kinematics_failure", FaultReaction::kQuickStop},
    {FaultCode::kDriveLostEnable, "drive_lost_enable", FaultReaction::kQuickStop},
    {FaultCode::kEnableTimeout, "enable_timeout", FaultReaction::kDisable},
    {FaultCode::kTrajectoryFailure, "trajectory_failure", FaultReaction::kHold},
    {FaultCode::kHomingTimeout, "homing_timeout", FaultReaction::kDisable},
    {FaultCode::kHomingStopNotFound, "homing_stop_not_found", FaultReaction::kDisable},
    {FaultCode::kHomingThresholdEarly, "homing_threshold_early", FaultReaction::kDisable},
    {FaultCode::kHomingDriveError, "homing_drive_error", FaultReaction::kDisable},
}};

constexpr const FaultInfo& fault_info(FaultCode c) noexcept {
  const auto i = static_cast<std::size_t>(c);
  return i < kFaultCodeCount ? kFaultTable[i] : kFaultTable[0];
}
constexpr std::string_view fault_name(FaultCode c) noexcept { return fault_info(c).name; }
constexpr FaultReaction fault_reaction(FaultCode c) noexcept { return fault_info(c).reaction; }

constexpr std::string_view reaction_name(FaultReaction r) noexcept {
  switch (r) {
    case FaultReaction::kNone:
      return "none";
    case FaultReaction::kHold:
      return "hold";
    case FaultReaction::kQuickStop:
      return "quick_stop";
    case FaultReaction::kDisable:
      return "disable";
  }
  return "unknown";
}

// The table is indexed by code: a reordering would silently change names on the wire.
static_assert([] {
  for (std::size_t i = 0; i < kFaultCodeCount; ++i)
    if (static_cast<std::size_t>(kFaultTable[i].code) != i) return false;
  return true;
}());

inline constexpr std::uint8_t kAllAxes = 0xFF;  // FaultRecord::axis for faults of no one axis

// One latched fault as reported to the host.
struct FaultRecord {
  FaultCode code = FaultCode::kNone;
  std::uint8_t axis = kAllAxes;  // 0..2, or kAllAxes
  std::uint64_t cycle = 0;       // controller cycle number at detection
  std::uint32_t detail = 0;      // EMCY error code, statusword, missed-cycle count, ...
};

}  // namespace hip::control
