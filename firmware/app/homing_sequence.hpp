// firmware/app/homing_sequence.hpp: homing of the parallel mechanism: finds the zero offset of
// each axis's incremental encoder with the drives' own homing mode (CiA 402-2 section 9, EPOS4
// 6060 = 6; the emulator's sim/epos/homing_mode.hpp) against the mechanical stops of
// firmware/model/homing_parameters.hpp.
//
// How the three chains are homed without a singularity or a chain in its stop: one chain at a
// time, in the order 1, 2, 3, the other two enabled in homing mode without the start bit, which
// holds them where they are. The stops bound every proximal angle, and the whole box of angles
// they leave is singularity-free (tests/model: HomingParameters.StopBoxIsSingularityFree). A chain
// driven to its own stop with the others held therefore stays inside that box the whole way,
// whatever the unknown start was; the held chains do not move, so they cannot reach theirs.
//
// Sequence (one SDO transfer at a time per drive, all after the cyclic work of the cycle):
//   1. every drive: 6098 method, 6099:01/02 speeds, 609A acceleration, 30B2 current threshold,
//      607C home offset, 6060 = 6; then all three enabled (they hold).
//   2. chain i: controlword bit 4 set; homing attained (statusword bit 12) within axis_timeout,
//      else homing_timeout; bit 13, or any drive leaving Operation enabled, is homing_drive_error;
//      travel beyond the stop box (stop-to-stop plus the stop tolerance) is homing_stop_not_found.
//      With an index method the search's turning point (where the current threshold tripped) must
//      lie stop_tolerance from where the stop is, measured from the index the drive homed on: short
//      of it is homing_threshold_early (a load stopped the chain, not the stop), beyond it
//      homing_stop_not_found; a search back from the turning point that runs further than that
//      without meeting the index is homing_threshold_early as well (the index lies behind the
//      start, which only an early trip leaves; a stop placed further out than the parameters say
//      shows the same way). (Methods -3 / -4 take the trip point itself as the reference, so
//      an early trip cannot be told from the stop there.) Bit 4 is then cleared; the chain holds.
//   3. every drive: 30B1 read back; zero_offset = 30B1 - 607C - the reference's counts from
//      theta = 0; 6060 = 10 (CST) while enabled; the master gets the offsets and the controller
//      enters enabled, holding the pose.
// A fault (or a disable) clears bit 4 on every drive and puts 6060 back to 10 (restoring); the
// controller's fault reaction disables the drives meanwhile.
//
// Persistence: the MR encoders are incremental. The offsets hold only while the drives stay
// powered and keep counting: a drive power cycle, an NMT reset node, an encoder error or a
// boot-up seen by the master loses them (the drive's counter restarts wherever the shaft is), and
// so does a firmware restart (the offsets live in RAM). Storing 30B1 on the drive (1010) keeps the
// value written there, not the shaft's position, so it cannot replace homing after power-up;
// nothing here pretends otherwise. How they are invalidated: the node (controller_node.cpp,
// homing_inputs) forgets them when the master counts a drive's reboot (boot-up seen, drive
// reconfigured), so the controller returns to homing required after the fault's reset; a
// firmware restart starts without them. Nothing persistent feeds them back: a drive's 1010 store
// (hipctl commission --store) keeps configuration only (what this sequence writes, 6098-609A,
// 30B2, 607C, is rewritten at every homing), and the MCU's parameter record
// (param_store.hpp) holds the rig's parameters, never an offset. No heap, no exceptions.
#pragma once

#include <array>
#include <cstdint>

#include "firmware/canopen/canopen_master.hpp"
#include "firmware/control/fault_codes.hpp"
#include "firmware/model/homing_parameters.hpp"
#include "hal/can.hpp"

namespace hip::app {

// What the sequence writes and checks per axis, in drive units (make_homing_plan()).
struct HomingAxisPlan {
  std::int8_t method = -1;
  std::uint32_t switch_speed_rpm = 1;
  std::uint32_t zero_speed_rpm = 1;
  std::uint32_t acceleration_rpm_s = 1;
  std::uint16_t current_threshold_mA = 1;
  std::int32_t home_offset = 0;        // 607C
  std::int64_t reference_counts = 0;   // counts of the reference from theta = 0
  int search_direction = 1;            // towards the stop (sign of the counts)
  bool check_trip = false;             // an index method: the trip point can be checked
  std::int64_t trip_to_reference = 0;  // counts from the trip point (the stop) to the reference
  std::int64_t tolerance_counts = 0;   // stop_tolerance
  std::int64_t max_travel_counts = 0;  // stop box plus tolerance
};

struct HomingPlan {
  std::array<HomingAxisPlan, 3> axis{};
  hal::Nanos axis_timeout = 20'000'000'000;
};

// The methods a home command may ask for (model::homing_reference_angle has a reference for
// them): the current threshold on the stops with and without the index, and the actual position.
// The index methods 33 / 34 are not among them: no stop bounds their search on the mechanism.
inline constexpr std::array<std::int8_t, 5> kPlannedHomingMethods = {-1, -2, -3, -4, 37};
constexpr bool homing_method_planned(int method) noexcept {
  for (std::int8_t m : kPlannedHomingMethods)
    if (m == method) return true;
  return false;
}

// A plan per planned method, made at configuration (the plans take double arithmetic, which the
// MCU's cycle must not): the parameter file's method is `configured`, a home command picks one.
struct HomingPlans {
  std::array<HomingPlan, kPlannedHomingMethods.size()> by_method{};
  std::size_t configured = 0;
  // The plan for `method` (0 or one not planned: the configured one).
  const HomingPlan& for_method(int method) const noexcept {
    for (std::size_t k = 0; k < kPlannedHomingMethods.size(); ++k)
      if (kPlannedHomingMethods[k] == method) return by_method[k];
    return by_method[configured];
  }
  const HomingPlan& configured_plan() const noexcept { return by_method[configured]; }
};

// The plan for parameters with `counts_per_turn` encoder counts per motor turn and the gear ratios.
HomingPlan make_homing_plan(const model::HomingParameters<double>& h, int counts_per_turn,
                            const std::array<double, 3>& gear_ratio) noexcept;
// Every planned method's plan from the same parameters, h.method's as the configured one.
HomingPlans make_homing_plans(const model::HomingParameters<double>& h, int counts_per_turn,
                              const std::array<double, 3>& gear_ratio) noexcept;

class HomingSequence {
 public:
  enum class Phase : std::uint8_t {
    kIdle,
    kConfigure,
    kEnable,
    kHome,
    kFinish,
    kDone,
    kRestore,
    kFailed
  };

  void start(const HomingPlan& plan, hal::Nanos now) noexcept;
  // Ends a running sequence: bits cleared, 6060 back to CST (kRestore, then kFailed).
  void abort(hal::Nanos now) noexcept;
  // One cycle, after the feedback was collected and before the master's end_cycle.
  void step(canopen::CanopenMaster& m, hal::Nanos now) noexcept;

  Phase phase() const noexcept { return phase_; }
  // The sequence drives the drives (the controller's drive requests do not apply).
  bool driving() const noexcept {
    return phase_ == Phase::kConfigure || phase_ == Phase::kEnable || phase_ == Phase::kHome ||
           phase_ == Phase::kFinish;
  }
  bool done() const noexcept { return phase_ == Phase::kDone; }
  control::FaultCode fault() const noexcept { return fault_; }
  std::uint8_t fault_axis() const noexcept { return fault_axis_; }
  const std::array<std::int32_t, 3>& zero_offsets() const noexcept { return zero_; }
  // Per axis: the search's turning point to the reference, counts, for the report.
  const std::array<std::int64_t, 3>& trip_distance() const noexcept { return trip_distance_; }
  hal::Nanos started() const noexcept { return t_start_; }
  hal::Nanos finished() const noexcept { return t_end_; }

 private:
  void fail(control::FaultCode c, std::size_t axis, hal::Nanos now) noexcept;
  // Starts the step-th SDO write of the configuration on drive i; false when all were written.
  bool configure_write(canopen::SdoClient& sdo, std::size_t i, int step, hal::Nanos now) noexcept;
  // The SDO of drive i is idle or finished ok (true), failed (fault), or busy (false).
  bool sdo_ready(canopen::CanopenMaster& m, std::size_t i, hal::Nanos now) noexcept;
  void home_axis(canopen::CanopenMaster& m, hal::Nanos now) noexcept;
  // May an SDO transfer start now (one at a time, a quiet cycle between; homing_sequence.cpp)?
  bool take_sdo_slot() noexcept;

  HomingPlan plan_{};
  Phase phase_ = Phase::kIdle;
  control::FaultCode fault_ = control::FaultCode::kNone;
  std::uint8_t fault_axis_ = control::kAllAxes;
  std::array<int, 3> sdo_step_{};
  int sdo_quiet_ = 0;     // cycles in a row without a transfer in flight
  std::size_t axis_ = 0;  // the chain being homed
  bool axis_started_ = false;
  hal::Nanos axis_t0_ = 0, t_start_ = 0, t_end_ = 0;
  std::int64_t start_pos_ = 0, extreme_ = 0, prev_pos_ = 0, rest_pos_ = 0;
  bool have_prev_ = false;
  bool shifted_ = false;
  int attained_cycles_ = 0;
  std::array<std::int32_t, 3> zero_{};
  std::array<std::int64_t, 3> trip_distance_{};
};

}  // namespace hip::app
