// firmware/control/supervisor.hpp: the safety supervisor, which has the final say over the
// torques and the drive requests. It detects faults from the cycle's inputs, latches them
// (code, name, axis, cycle, detail) until an explicit reset, and reports the most severe
// reaction of the latched faults (fault_codes.hpp defines each fault's reaction).
//
// Detection latency, in control cycles after the condition first appears in the inputs (each is
// tested in tests/control/test_supervisor.cpp):
//   emergency_stop, drive_emcy, drive_status_fault, drive_heartbeat_lost (after the master's
//   consumer timeout), workspace_limit, singularity, kinematics_failure, drive_lost_enable,
//   enable_timeout, trajectory_failure, host_keepalive_lost (after its timeout): 1 (the same step)
//   feedback_missing: tpdo_missing_cycles consecutive cycles without a fresh TPDO (default 3)
//   overspeed: overspeed_cycles (default 2) consecutive estimates above the speed limit
//   torque_limit: torque_saturation_cycles (default 100 = 0.1 s) of demand beyond the limit
//   current_limit: current_cycles (default 5) of measured |current| above the current limit
//   cycle_overrun: overrun_cycles (default 3) consecutive overruns reported by the application
// Counting faults use consecutive cycles so that one noisy sample (a quantised rate, one late
// TPDO, one scheduling hiccup on Linux) does not stop the robot, while a real loss does in a
// bounded time. Faults are detected in every mode, but feedback, heartbeat and drive-state faults
// only once the drives are configured (the inputs mean nothing before that).
//
// Overspeed is a fault of a powered drive only (Operation enabled or Quick stop active): with the
// power stage off nothing drives the motor, so a joint that falls (a disable reaction without a
// brake, or the user's disable under a load) is not the controller losing control of the speed,
// and latching overspeed then would only ask for one more reset. The fall is still reported:
// unpowered_motion() has a bit per motor that moved beyond the speed limit for overspeed_cycles
// while unpowered; it stays set until clear_unpowered_motion() (the controller clears it when the
// drives are enabled again), so the status shows it after the fact.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>

#include "firmware/control/fault_codes.hpp"

namespace hip::control {

template <typename S>
struct SupervisorConfig {
  // rad/s of theta: Table 1 maximum velocity 30 r/min = 30 * 2 pi / 60 rad/s.
  S speed_limit = S(30) * S(2) * std::numbers::pi_v<S> / S(60);
  S singularity_margin = S(0.05);  // minimum a_margin and b_margin (dimensionless, jacobian.hpp)
  S current_limit = S(0);          // A, 0 = not checked (no current feedback)
  int tpdo_missing_cycles = 3;
  int overspeed_cycles = 2;
  int torque_saturation_cycles = 100;
  int current_cycles = 5;
  int overrun_cycles = 3;
};

// Per-axis inputs of one cycle.
template <typename S>
struct SupervisorAxisInput {
  bool fresh = true;              // a new TPDO arrived this cycle
  bool drive_fault = false;       // statusword: Fault or Fault reaction active
  bool drive_enabled = false;     // statusword: Operation enabled
  bool heartbeat_ok = true;       // the master's heartbeat consumer has not timed out
  std::uint16_t emcy_code = 0;    // last EMCY error code (0 = none / error reset)
  std::uint16_t statusword = 0;   // for the report
  bool powered = true;            // statusword: Operation enabled or Quick stop active
  S thetadot = S(0);              // rad/s, the filtered estimate
  bool torque_saturated = false;  // this cycle's demand exceeded the torque limit
  bool current_valid = false;
  S current = S(0);  // A, measured (when the PDO mapping carries it)
};

template <typename S>
struct SupervisorInput {
  std::uint64_t cycle = 0;
  bool drives_configured = false;
  bool drives_expected_enabled = false;  // the controller is in enabled / moving
  std::array<SupervisorAxisInput<S>, 3> axis{};
  bool emergency_stop = false;
  bool keepalive_lost = false;  // jog running and the host keepalive timed out
  bool workspace_ok = true;     // estimated q inside the workspace limits
  bool kinematics_ok = true;    // forward kinematics converged on the home branch
  S a_margin = S(1), b_margin = S(1);
  bool overrun = false;  // the application's overrun flag for the previous cycle
  bool enable_timeout = false;
  bool trajectory_failure = false;
};

template <typename S>
class Supervisor {
 public:
  static constexpr std::size_t kMaxLatched = 16;

  const SupervisorConfig<S>& config() const noexcept { return cfg_; }
  void configure(const SupervisorConfig<S>& c) noexcept { cfg_ = c; }

  // Checks one cycle's inputs, latches what it finds, returns the number of new faults.
  int check(const SupervisorInput<S>& in) noexcept {
    int added = 0;
    auto latch_if = [&](bool cond, FaultCode c, std::uint8_t axis, std::uint32_t detail) {
      if (cond && latch(c, axis, in.cycle, detail)) ++added;
    };
    latch_if(in.emergency_stop, FaultCode::kEmergencyStop, kAllAxes, 0);
    if (in.drives_configured) {
      for (std::uint8_t i = 0; i < 3; ++i) {
        const auto& a = in.axis[i];
        latch_if(a.emcy_code != 0, FaultCode::kDriveEmcy, i, a.emcy_code);
        latch_if(a.drive_fault, FaultCode::kDriveStatusFault, i, a.statusword);
        latch_if(!a.heartbeat_ok, FaultCode::kDriveHeartbeatLost, i, 0);
        missing_[i] = a.fresh ? 0 : missing_[i] + 1;
        latch_if(missing_[i] >= cfg_.tpdo_missing_cycles, FaultCode::kFeedbackMissing, i,
                 static_cast<std::uint32_t>(missing_[i]));
        latch_if(in.drives_expected_enabled && !a.drive_enabled && !a.drive_fault,
                 FaultCode::kDriveLostEnable, i, a.statusword);
      }
    }
    for (std::uint8_t i = 0; i < 3; ++i) {
      const auto& a = in.axis[i];
      const bool fast = std::abs(a.thetadot) > cfg_.speed_limit;
      overspeed_[i] = fast && a.powered ? overspeed_[i] + 1 : 0;
      latch_if(overspeed_[i] >= cfg_.overspeed_cycles, FaultCode::kOverspeed, i,
               static_cast<std::uint32_t>(std::abs(a.thetadot) * S(1000)));  // mrad/s
      unpowered_fast_[i] = fast && !a.powered ? unpowered_fast_[i] + 1 : 0;
      if (unpowered_fast_[i] >= cfg_.overspeed_cycles)
        unpowered_motion_ |= static_cast<std::uint8_t>(1u << i);
      saturated_[i] = a.torque_saturated ? saturated_[i] + 1 : 0;
      latch_if(saturated_[i] >= cfg_.torque_saturation_cycles, FaultCode::kTorqueLimit, i,
               static_cast<std::uint32_t>(saturated_[i]));
      const bool over_current =
          cfg_.current_limit > S(0) && a.current_valid && std::abs(a.current) > cfg_.current_limit;
      overcurrent_[i] = over_current ? overcurrent_[i] + 1 : 0;
      latch_if(overcurrent_[i] >= cfg_.current_cycles, FaultCode::kCurrentLimit, i,
               static_cast<std::uint32_t>(std::abs(a.current) * S(1000)));  // mA
    }
    latch_if(in.keepalive_lost, FaultCode::kHostKeepaliveLost, kAllAxes, 0);
    latch_if(!in.workspace_ok, FaultCode::kWorkspaceLimit, kAllAxes, 0);
    latch_if(!in.kinematics_ok, FaultCode::kKinematicsFailure, kAllAxes, 0);
    const S margin = in.a_margin < in.b_margin ? in.a_margin : in.b_margin;
    latch_if(in.kinematics_ok && margin < cfg_.singularity_margin, FaultCode::kSingularity,
             kAllAxes, static_cast<std::uint32_t>(margin * S(1e6)));  // ppm
    overruns_ = in.overrun ? overruns_ + 1 : 0;
    latch_if(overruns_ >= cfg_.overrun_cycles, FaultCode::kCycleOverrun, kAllAxes,
             static_cast<std::uint32_t>(overruns_));
    latch_if(in.enable_timeout, FaultCode::kEnableTimeout, kAllAxes, 0);
    latch_if(in.trajectory_failure, FaultCode::kTrajectoryFailure, kAllAxes, 0);
    return added;
  }

  // Latches a fault unless the same code and axis is already latched. Returns true if new.
  bool latch(FaultCode c, std::uint8_t axis, std::uint64_t cycle, std::uint32_t detail) noexcept {
    for (std::size_t k = 0; k < count_; ++k)
      if (latched_[k].code == c && latched_[k].axis == axis) return false;
    if (count_ == kMaxLatched) {
      ++overflow_;  // still reacts: the reaction is recomputed from every code ever latched
    } else {
      latched_[count_++] = FaultRecord{c, axis, cycle, detail};
    }
    const FaultReaction r = fault_reaction(c);
    if (static_cast<int>(r) > static_cast<int>(reaction_)) reaction_ = r;
    return true;
  }

  // The explicit reset: clears every latched fault and counter. A condition still present
  // latches again at the next check.
  void reset() noexcept {
    count_ = 0;
    overflow_ = 0;
    reaction_ = FaultReaction::kNone;
    missing_ = {};
    overspeed_ = {};
    saturated_ = {};
    overcurrent_ = {};
    overruns_ = 0;
  }

  // Bit i: motor i moved beyond the speed limit while its drive was unpowered (see the header).
  std::uint8_t unpowered_motion() const noexcept { return unpowered_motion_; }
  void clear_unpowered_motion() noexcept {
    unpowered_motion_ = 0;
    unpowered_fast_ = {};
  }

  bool faulted() const noexcept { return count_ > 0 || overflow_ > 0; }
  FaultReaction reaction() const noexcept { return reaction_; }
  std::size_t count() const noexcept { return count_; }
  const FaultRecord& fault(std::size_t k) const noexcept { return latched_[k]; }
  const std::array<FaultRecord, kMaxLatched>& faults() const noexcept { return latched_; }
  bool has(FaultCode c) const noexcept {
    for (std::size_t k = 0; k < count_; ++k)
      if (latched_[k].code == c) return true;
    return false;
  }

 private:
  SupervisorConfig<S> cfg_{};
  std::array<FaultRecord, kMaxLatched> latched_{};
  std::size_t count_ = 0;
  std::uint32_t overflow_ = 0;
  FaultReaction reaction_ = FaultReaction::kNone;
  std::array<int, 3> missing_{}, overspeed_{}, saturated_{}, overcurrent_{}, unpowered_fast_{};
  std::uint8_t unpowered_motion_ = 0;
  int overruns_ = 0;
};

}  // namespace hip::control
