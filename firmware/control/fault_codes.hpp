// firmware/control/fault_codes.hpp: the supervisor's faults as a stable numbered enum, each with
// a stable name (telemetry and hipctl print it) and the fault-reaction policy: one defined
// reaction, what holds the joint against gravity meanwhile, when power is removed, and why. The
// numbers are part of the host protocol: never renumber, only append (the moteus fw/error.h idea).
//
// Reactions, in increasing severity (the most severe active fault wins):
//   hold       drives stay enabled; the desired motion ramps to rest and the PID holds that pose
//              with the model's gravity torque at the measured pose as its feedforward (in motor
//              space when there is no valid pose: recovery, controller.hpp); power stays on;
//   quick_stop the drives get the CiA 402 Quick stop command (EPOS4 605A = 6: ramp, then stay in
//              Quick stop active, power stage on, zero speed held by the drive's own velocity
//              loop on its own encoder) and the target torque is 0; the brake output engages
//              (it follows Operation enabled, sim/epos/brake_output.hpp);
//   disable    the drives get Disable voltage (power stage off) and the target torque is 0: only
//              the holding brake holds the joint, where the parameter file fits one
//              ([brake] fitted), and otherwise nothing does: the joint falls.
// Holding is chosen wherever the feedback is good and the drives answer, because dropping a
// gravity-loaded joint is the greater hazard; disable only where a drive cannot hold (it is in
// fault, or its current is out of bounds). A hardware e-stop that must remove power goes through
// the drives' STO inputs, beside this software path.
// After a reset the drives come back with the torque starting from the gravity value at the
// measured pose (controller.hpp: resume), never from zero.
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

// What holds the joint against gravity while the fault is latched.
enum class JointHolder : std::uint8_t {
  kController = 0,  // the controller: PID on the held pose + gravity torque, drives enabled
  kDrives = 1,  // the drives on their own (quick stop's zero-speed hold) and the brake if fitted
  kBrake = 2,   // only the holding brake if fitted; without one, nothing: the joint falls
};

struct FaultInfo {
  FaultCode code;
  std::string_view name;
  FaultReaction reaction;
  JointHolder holder;
  std::string_view power_off;  // when the power stages are switched off
  std::string_view why;        // why this reaction and not a gentler or a harsher one
};

inline constexpr std::array<FaultInfo, kFaultCodeCount> kFaultTable{{
    {FaultCode::kNone, "none", FaultReaction::kNone, JointHolder::kController, "", ""},
    {FaultCode::kEmergencyStop, "emergency_stop", FaultReaction::kHold, JointHolder::kController,
     "never by this path (user disable, or the drives' STO)",
     "feedback good, drives answer: stopping and holding keeps a loaded leg from dropping"},
    {FaultCode::kDriveEmcy, "drive_emcy", FaultReaction::kDisable, JointHolder::kBrake, "at once",
     "a drive reported a fault: its axis has no torque and the others cannot hold 3 DOF alone"},
    {FaultCode::kDriveStatusFault, "drive_status_fault", FaultReaction::kDisable,
     JointHolder::kBrake, "at once", "as drive_emcy: the statusword says Fault"},
    {FaultCode::kDriveHeartbeatLost, "drive_heartbeat_lost", FaultReaction::kHold,
     JointHolder::kController, "never by this fault",
     "the TPDOs still arrive (else feedback_missing latched first, 3 cycles < the heartbeat "
     "timeout, and its quick stop wins): the drive answers, holding is safe"},
    {FaultCode::kFeedbackMissing, "feedback_missing", FaultReaction::kQuickStop,
     JointHolder::kDrives, "never by this fault (the drives hold zero speed on their own encoders)",
     "the controller is blind: the drives hold on their own feedback"},
    {FaultCode::kHostKeepaliveLost, "host_keepalive_lost", FaultReaction::kHold,
     JointHolder::kController, "never", "the mechanism is healthy; only the host went quiet"},
    {FaultCode::kWorkspaceLimit, "workspace_limit", FaultReaction::kHold, JointHolder::kController,
     "never", "feedback good: hold where it stopped; reset enters recovery if still outside"},
    {FaultCode::kSingularity, "singularity", FaultReaction::kHold, JointHolder::kController,
     "never", "feedback good: hold where it stopped (motor space); reset enters recovery"},
    {FaultCode::kOverspeed, "overspeed", FaultReaction::kQuickStop, JointHolder::kDrives, "never",
     "the controller's loop lost control of the speed: the drives stop on their own ramp"},
    {FaultCode::kTorqueLimit, "torque_limit", FaultReaction::kQuickStop, JointHolder::kDrives,
     "never", "the controller cannot reach its demand: the drives stop on their own"},
    {FaultCode::kCurrentLimit, "current_limit", FaultReaction::kDisable, JointHolder::kBrake,
     "at once", "a winding carries more than its limit: holding would overheat it"},
    {FaultCode::kCycleOverrun, "cycle_overrun", FaultReaction::kQuickStop, JointHolder::kDrives,
     "never", "the controller runs late: the drives hold on their own timing"},
    {FaultCode::kKinematicsFailure, "kinematics_failure", FaultReaction::kHold,
     JointHolder::kController, "never",
     "no pose, but each motor's angle is good: hold in motor space; reset enters recovery"},
    {FaultCode::kDriveLostEnable, "drive_lost_enable", FaultReaction::kQuickStop,
     JointHolder::kDrives, "never",
     "one drive stopped driving: the others stop and hold on their own"},
    {FaultCode::kEnableTimeout, "enable_timeout", FaultReaction::kDisable, JointHolder::kBrake,
     "at once", "the drives never reached Operation enabled: there is nothing to hold with"},
    {FaultCode::kTrajectoryFailure, "trajectory_failure", FaultReaction::kHold,
     JointHolder::kController, "never", "the planned pose failed, the measured one is good"},
    {FaultCode::kHomingTimeout, "homing_timeout", FaultReaction::kDisable, JointHolder::kBrake,
     "at once", "homing did not end in time: the offsets are unknown, nothing may drive the joint"},
    {FaultCode::kHomingStopNotFound, "homing_stop_not_found", FaultReaction::kDisable,
     JointHolder::kBrake, "at once",
     "a chain ran past where its stop should be: the zero is unknown"},
    {FaultCode::kHomingThresholdEarly, "homing_threshold_early", FaultReaction::kDisable,
     JointHolder::kBrake, "at once",
     "the current threshold tripped before the stop: something is in the way"},
    {FaultCode::kHomingDriveError, "homing_drive_error", FaultReaction::kDisable,
     JointHolder::kBrake, "at once", "the drive reported a homing error: its zero is unknown"},
}};

constexpr const FaultInfo& fault_info(FaultCode c) noexcept {
  const auto i = static_cast<std::size_t>(c);
  return i < kFaultCodeCount ? kFaultTable[i] : kFaultTable[0];
}
constexpr std::string_view fault_name(FaultCode c) noexcept { return fault_info(c).name; }
constexpr FaultReaction fault_reaction(FaultCode c) noexcept { return fault_info(c).reaction; }

constexpr std::string_view holder_name(JointHolder h) noexcept {
  switch (h) {
    case JointHolder::kController:
      return "controller (PID + gravity torque)";
    case JointHolder::kDrives:
      return "drives (quick stop hold) + brake if fitted";
    case JointHolder::kBrake:
      return "brake if fitted, else nothing";
  }
  return "unknown";
}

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
