// firmware/app/node_config.hpp: everything the controller node is configured with, derived from
// the one model parameter set so that the master (encoder resolution, gear ratio, current limit,
// torque constant) and the control core (model, gains, limits) cannot disagree.
//
// Cycle timing (docs/DESIGN.md section 2): SYNC at t = k * period; the TPDOs are collected until
// t + collect_offset; the cycle's work must end by t + period (deadline_budget), otherwise it
// counts as a deadline miss and the controller is told it overran.
//
// Gain limits (HostGain range checks): model/gain_bounds.hpp's, from the mechanism (payload,
// gearhead) instead of fixed numbers: at most the gains of a 50 Hz bandwidth, and a kp no lower
// than what holds the rig's gravity load (refused in every mode: it takes effect at the next
// enable).
#pragma once

#include <cmath>
#include <cstdint>
#include <string_view>

#include "firmware/app/homing_sequence.hpp"
#include "firmware/app/real.hpp"
#include "firmware/canopen/canopen_master.hpp"
#include "firmware/control/controller_io.hpp"
#include "firmware/control/default_config.hpp"
#include "firmware/model/gain_bounds.hpp"
#include "firmware/model/parameters.hpp"

namespace hip::app {

// How late the drives' feedback may be, by the kind of bus the node runs on. A stated property of
// the configuration, not a hidden allowance: the Linux port picks it from its bus string and
// prints it at start-up (firmware/port/linux/main.cpp).
//   CAN (a real adapter, or the MCU's bxCAN): the drives answer a SYNC within microseconds and the
//   frames take ~0.2 ms on a 1 Mbit/s wire, so the TPDOs are collected until 0.5 ms after the SYNC
//   and feedback_missing trips after 3 cycles in a row without a fresh TPDO (supervisor.hpp).
//   Software bus (UDP multicast on loopback or a vcan interface between processes of a
//   general-purpose kernel; not lockstep, whose virtual time is exact): the drives are processes;
//   each answer costs two scheduler wake-ups, and a loaded or virtualised machine delays a
//   wake-up by one to several ms now and then (late wake-ups even of a SCHED_FIFO thread, single
//   stalls of a few ms, and occasional stalls of a whole vCPU that no priority inside the guest
//   can prevent). So the TPDOs are collected until 0.8 ms (0.2 ms left for the step, the RPDOs
//   and the host stage, whose own wake-ups are as late), and feedback_missing and cycle_overrun
//   trip after 10 cycles in a row: 10 ms of stale feedback or late cycles, within the 50 ms
//   heartbeat consumer time that still catches a drive process that has stopped. (At 30 r/min,
//   Table 1's speed limit, 10 ms is 0.03 rad of travel.) The event-driven emulators (hip-sim,
//   epos-sim) answer well inside 0.8 ms even under load (hip-firmware's feedback timing report
//   prints the spread).
enum class BusKind : std::uint8_t { kCan, kSoftware };

struct FeedbackTolerance {
  hal::Nanos collect_offset;  // TPDO collection deadline after the SYNC
  int tpdo_missing_cycles;    // consecutive cycles without a fresh TPDO before feedback_missing
  int overrun_cycles;         // consecutive late cycles before cycle_overrun
};

inline constexpr FeedbackTolerance kCanFeedbackTolerance{500'000, 3, 3};
inline constexpr FeedbackTolerance kSoftwareBusFeedbackTolerance{800'000, 10, 10};

constexpr FeedbackTolerance feedback_tolerance(BusKind kind) noexcept {
  return kind == BusKind::kCan ? kCanFeedbackTolerance : kSoftwareBusFeedbackTolerance;
}

constexpr std::string_view bus_kind_name(BusKind kind) noexcept {
  return kind == BusKind::kCan ? "CAN" : "software bus";
}

// In the node's scalar: the host stage compares a gain request against them in the cycle.
struct GainLimits {
  std::array<Real, 3> kp_min{}, kp_max{}, ki_max{}, kd_max{};  // per axis, motor-shaft units
  Real cutoff_min_hz = static_cast<Real>(model::kMinDerivativeCutoffHz);
  Real cutoff_max_hz = static_cast<Real>(model::kMaxDerivativeCutoffHz);
};

struct NodeConfig {
  control::ControllerConfig<Real> controller{};  // its period is this config's (the node sets it)
  canopen::MasterConfig master{};
  // The cycle's period and the bus's bit rate: their one source. The node gives the period to the
  // control core (controller.period) and both to the bus-load figures (canopen::bus_load_input).
  hal::Nanos period = 1'000'000;
  hal::Nanos collect_offset = 500'000;  // TPDO collection deadline after the SYNC
  // The control step's nominal time after the SYNC: the time the trajectory is sampled at (the
  // feedforward's 1.5 ms lead counts from it). Fixed, not the collection deadline, so a software
  // bus's later deadline does not shift the reference (lockstep and the CAN ports collect at 0.5
  // ms).
  hal::Nanos step_time_offset = 500'000;
  hal::Nanos deadline_budget = 1'000'000;  // the cycle's work must end within this after SYNC
  std::uint32_t bitrate = 1'000'000;       // bit/s (see period)
  GainLimits gain_limits{};
  int shutdown_cycles = 50;
  hal::Nanos reset_drive_timeout =
      300'000'000;  // wait this long for the drive fault resets before the core's reset
  // false: the encoders' zero offsets are unknown at start-up (a power-up anywhere), so the
  // controller waits in homing required until `hipctl home` ran the homing sequence with `homing`
  // (homing_sequence.hpp). true (the default): the machine is calibrated, the zero offsets below
  // hold (the drives powered up at the home pose).
  bool offsets_known = true;
  HomingPlans homing{};  // per method; a home command's arg picks one (homing_sequence.hpp)
};

// The ports' start-up mode (hip-firmware, the MCU image): with incremental encoders (the
// parameter file's [encoder] absolute = false, the paper's rig) the count restarts wherever the
// joint is at power-up, so the zero offsets are unknown and the controller starts in homing
// required. That is the default because the person at the bench cannot see a wrong zero: a
// controller that assumed one would track a pose offset by wherever the joint was switched on,
// while one that waits only asks for `hipctl home` once. The offsets hold at power-up only with
// absolute encoders or when the operator states that the joint was powered up held at the home
// pose (`assume_home_pose`: hip-firmware --assume-home-pose; the simulators, whose plant starts
// there).
template <typename S>
constexpr bool offsets_known_at_power_up(const model::Parameters<S>& p,
                                         bool assume_home_pose) noexcept {
  return p.encoder.absolute || assume_home_pose;
}

// The configuration for parameter set `p` (the paper's defaults or a TOML file's), on a bus of
// kind `bus` (see FeedbackTolerance above; the defaults of NodeConfig are CAN's).
// (Any scalar: the controller's part is built in the node's, app::Real.)
template <typename S>
NodeConfig make_node_config(const model::Parameters<S>& p, BusKind bus = BusKind::kCan) {
  NodeConfig c;
  const model::Parameters<Real> pr = model::cast_parameters<Real>(p);
  c.controller = control::default_controller_config<Real>(pr);
  const model::GainBounds b = model::gain_bounds(model::cast_parameters<double>(p));
  for (std::size_t i = 0; i < 3; ++i) {
    c.gain_limits.kp_min[i] = static_cast<Real>(b.kp_min[i]);
    c.gain_limits.kp_max[i] = static_cast<Real>(b.kp_max[i]);
    c.gain_limits.ki_max[i] = static_cast<Real>(b.ki_max[i]);
    c.gain_limits.kd_max[i] = static_cast<Real>(b.kd_max[i]);
  }
  canopen::MasterConfig& m = c.master;
  m.drive_count = 3;
  for (std::size_t i = 0; i < 3; ++i) {
    m.drives[i].node = static_cast<canopen::NodeId>(i + 1);
    m.drives[i].units.gear_ratio = static_cast<canopen::Real>(p.drive[i].gear_ratio);
    m.drives[i].units.zero_offset =
        0;  // theta = 0 at the home pose (offsets_known; else homing finds it)
  }
  m.drive_params.encoder_pulses = static_cast<std::uint32_t>(p.encoder.counts_per_turn / 4);
  c.homing = make_homing_plans(
      model::HomingParameters<double>{}, p.encoder.counts_per_turn,
      {static_cast<double>(p.drive[0].gear_ratio), static_cast<double>(p.drive[1].gear_ratio),
       static_cast<double>(p.drive[2].gear_ratio)});
  m.drive_params.current_limit_mA =
      static_cast<std::uint32_t>(std::lround(static_cast<double>(p.current_limit) * 1000.0));
  m.drive_params.torque_constant_uNm_per_A =
      static_cast<std::uint32_t>(std::lround(static_cast<double>(p.motor.torque_constant) * 1e6));
  m.drive_params.resistance_mOhm =
      static_cast<std::uint32_t>(std::lround(static_cast<double>(p.motor.resistance) * 1e3));
  m.drive_params.inductance_uH =
      static_cast<std::uint16_t>(std::lround(static_cast<double>(p.motor.inductance) * 1e6));
  m.drive_params.thermal_time_constant_ds = static_cast<std::uint16_t>(
      std::lround(static_cast<double>(p.motor.thermal_time_constant_winding) * 10.0));
  const FeedbackTolerance t = feedback_tolerance(bus);
  c.collect_offset = t.collect_offset;
  c.controller.supervisor.tpdo_missing_cycles = t.tpdo_missing_cycles;
  c.controller.supervisor.overrun_cycles = t.overrun_cycles;
  return c;
}

}  // namespace hip::app
