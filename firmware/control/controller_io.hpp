// firmware/control/controller_io.hpp: the Controller's configuration, inputs and outputs (the
// data half of controller.hpp's API; see that file's header for the contract).
// Units: SI. theta is the joint-side (proximal link) angle of the model, i.e. the motor angle
// divided by the gear ratio with the zero offset removed (the CANopen edge converts counts);
// torques are at the motor shaft (what the drive's target torque 6071 means).
#pragma once

#include <array>
#include <cstdint>

#include "firmware/control/fault_codes.hpp"
#include "firmware/control/mode_machine.hpp"
#include "firmware/control/pid.hpp"
#include "firmware/control/recovery.hpp"
#include "firmware/control/supervisor.hpp"
#include "firmware/control/telemetry.hpp"
#include "firmware/control/timing_stats.hpp"
#include "firmware/control/trajectory_jog.hpp"
#include "firmware/control/trajectory_sample.hpp"
#include "firmware/model/parameters.hpp"
#include "firmware/model/workspace.hpp"

namespace hip::control {

using Nanos = std::int64_t;  // monotonic ns, as hal::Clock gives them

// What the application decoded from a drive's statusword (CiA 402 state, by mask).
enum class DriveStatus : std::uint8_t {
  kUnknown = 0,    // not configured / no statusword yet
  kDisabled = 1,   // switch on disabled, ready to switch on, switched on
  kEnabled = 2,    // operation enabled
  kQuickStop = 3,  // quick stop active
  kFault = 4,      // fault reaction active or fault
};

// What the controller asks each drive's CiA 402 state machine to reach (the master sequences
// the controlwords: shutdown, switch on, enable operation, the fault-reset edge).
enum class DriveRequest : std::uint8_t {
  kDisable = 0,     // disable voltage (power stage off)
  kEnable = 1,      // operation enabled
  kQuickStop = 2,   // quick stop (ramp, then stay in quick stop active)
  kFaultReset = 3,  // fault reset (rising edge of bit 7), then stay disabled
};

template <typename S>
struct AxisFeedback {
  S theta = S(0);      // rad, joint side
  bool fresh = false;  // a new TPDO for this SYNC arrived in time
  DriveStatus drive = DriveStatus::kUnknown;
  std::uint16_t statusword = 0;  // for fault reports
  std::uint16_t emcy_code = 0;   // latest EMCY error code since the last error reset, 0 = none
  bool heartbeat_ok = true;      // the master's heartbeat consumer has not timed out
  bool current_valid = false;    // the PDO mapping carries the current
  S current = S(0);              // A
};

// CommandType: mode_machine.hpp (the mode machine admits by it).
template <typename S>
struct HostCommand {
  CommandType type = CommandType::kNone;
  std::uint16_t id = 0;              // echoed in the reply
  Vec3<S> target = Vec3<S>::Zero();  // kMoveTo: q, rad
  S duration = S(0);                 // kMoveTo: s, exactly; 0 = shortest within the limits
  JogFrame jog_frame = JogFrame::kPlatform;
};

template <typename S>
struct JogInput {
  Vec3<S> setpoint = Vec3<S>::Zero();  // rad/s per platform axis or per motor (joint side)
  bool keepalive = false;              // a host keepalive (or jog setpoint) arrived this cycle
};

template <typename S>
struct ControllerInput {
  Nanos now = 0;
  bool drives_configured = false;  // the master finished SDO configuration, NMT operational
  std::array<AxisFeedback<S>, 3> axis{};
  HostCommand<S> command{};  // at most one command per cycle (the app queues the rest)
  JogInput<S> jog{};
  bool emergency_stop = false;  // level input, independent of the command queue
  bool overrun = false;         // the previous cycle overran its deadline
  TimingInput timing{};         // the previous cycle's measured durations
  // The application is shutting down and disables the drives itself: enabled or moving end in
  // ready at once (no stop ramp: the power stages go off now), and their disable is no fault.
  bool shutdown = false;
  // Homing (mode_machine.hpp): whether theta's zero offsets are known (false: configuring ends in
  // homing required), and what the application's homing sequence reports while in homing: done
  // (the offsets are set in this cycle's theta) or a fault of its own on an axis.
  bool offsets_known = true;
  bool homing_done = false;
  FaultCode homing_fault = FaultCode::kNone;
  std::uint8_t homing_fault_axis = kAllAxes;
};

struct CommandReply {
  bool valid = false;  // a reply is due this cycle
  CommandType command = CommandType::kNone;
  std::uint16_t id = 0;
  bool accepted = false;
  Refusal refusal = Refusal::kNone;
};

template <typename S>
struct ControllerOutput {
  std::array<S, 3> torque{};  // N*m at the motor shaft, after limits and supervisor
  std::array<DriveRequest, 3> drive{};
  Mode mode = Mode::kBoot;
  FaultReaction reaction = FaultReaction::kNone;
  std::uint8_t fault_count = 0;
  std::array<FaultRecord, 16> faults{};  // [0, fault_count): the latched faults, oldest first;
                                         // the step leaves the records after them as they were
  bool new_fault = false;                // a fault latched this cycle (report it to the host now)
  CommandReply reply{};                  // the reply to this cycle's command
  CommandReply motion_reply{};           // a planned motion's deferred reply (validation ended)
  Vec3<S> q_estimate = Vec3<S>::Zero();
  RecoveryStatus<S> recovery{};  // recovering in motor space, and from what (recovery.hpp)
  std::uint8_t unpowered_motion =
      0;  // bit per motor: moved beyond the speed limit unpowered (supervisor.hpp)
  TelemetryRecord<S> telemetry{};
};

template <typename S>
struct ControllerConfig {
  model::Parameters<S> parameters{};  // the model used for feedforward and kinematics
  std::array<PidGains<S>, 3> gains{};
  S torque_limit = S(0.45);  // N*m at the motor shaft (also capped by current_limit*k_t)
  MotionLimits<S> motion{};
  JogLimits<S> jog{};
  SupervisorConfig<S> supervisor{};
  model::WorkspaceLimits<S> workspace{};  // Table 1's ranges on q (model workspace.hpp)
  Nanos period = 1'000'000;               // ns, the nominal cycle
  Nanos enable_timeout = 500'000'000;     // ns for all drives to reach operation enabled
  bool feedforward = true;                // computed-torque feedforward (off: PID alone)
  // How far ahead of the measurement the torque acts: the RPDO computed from SYNC k is applied
  // by the drives at SYNC k+1 and held for one period (zero-order hold), so 1.5 periods. The
  // feedforward samples the trajectory that much later; the PID compares like with like (the
  // desired state at the measurement's time).
  Nanos feedforward_lead = 1'500'000;
  int fk_max_iterations = 8;  // Newton steps per cycle (seeded with the last q)
  // Planned motions keep this singularity margin (model workspace.hpp's default, 0.1); the
  // supervisor's own, lower margin (supervisor.singularity_margin) leaves room for tracking error.
  S plan_singularity_margin = model::kDefaultMarginThreshold<S>;
  S plan_check_interval = S(0.01);  // s between validated samples of a planned motion
  // The bound on a cycle's planning work (Controller::step): a commanded motion is first planned
  // (motion_planner.hpp), plan_candidates_per_cycle candidate durations checked per cycle (each a
  // fixed cost, quintic_peaks.hpp), then validated (motion_validator.hpp), plan_checks_per_cycle
  // checks per cycle; never both in one cycle. The controller holds meanwhile, and the host sees
  // "planning" (StatusSnapshot::planning).
  int plan_checks_per_cycle = 8;
  int plan_candidates_per_cycle = 4;
  RecoveryLimits<S> recovery{};  // motor-space jog and hold when the pose is not valid
  // After a fault, the drives come back with the torque starting at the gravity value at the
  // measured pose and the PID's gains ramped from 0 to full over this time (no drop, no jerk).
  S resume_ramp = S(0.3);  // s
};

}  // namespace hip::control
