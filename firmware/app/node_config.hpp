// firmware/app/node_config.hpp: everything the controller node is configured with, derived from
// the one model parameter set so that the master (encoder resolution, gear ratio, current limit,
// torque constant) and the control core (model, gains, limits) cannot disagree.
//
// Cycle timing (DESIGN.md section 2): SYNC at t = k * period; the TPDOs are collected until
// t + collect_offset; the cycle's work must end by t + period (deadline_budget), otherwise it
// counts as a deadline miss and the controller is told it overran.
//
// Gain limits (HostGain range checks): the gains default_controller_config() gives for a
// closed-loop bandwidth of kMaxGainBandwidthHz with damping kMaxGainDamping, on each axis's own
// inertia. Beyond that the 1 kHz loop with its 1.5-period torque delay has no phase margin left;
// the limits follow the mechanism (payload, gearhead) instead of being fixed numbers.
#pragma once

#include <cmath>
#include <cstdint>

#include "firmware/canopen/canopen_master.hpp"
#include "firmware/control/controller_io.hpp"
#include "firmware/control/default_config.hpp"
#include "firmware/model/parameters.hpp"

namespace hip::app {

inline constexpr double kMaxGainBandwidthHz = 50.0;
inline constexpr double kMaxGainDamping = 2.0;
inline constexpr double kMinDerivativeCutoffHz = 1.0;
inline constexpr double kMaxDerivativeCutoffHz = 400.0;  // below the 500 Hz Nyquist limit

struct GainLimits {
  std::array<double, 3> kp_max{}, ki_max{}, kd_max{};  // per axis, motor-shaft units
  double cutoff_min_hz = kMinDerivativeCutoffHz;
  double cutoff_max_hz = kMaxDerivativeCutoffHz;
};

struct NodeConfig {
  control::ControllerConfig<double> controller{};
  canopen::MasterConfig master{};
  hal::Nanos period = 1'000'000;
  hal::Nanos collect_offset = 500'000;   // TPDO collection deadline after the SYNC
  hal::Nanos deadline_budget = 1'000'000;  // the cycle's work must end within this after SYNC
  std::uint32_t bitrate = 1'000'000;     // bit/s, for the bus-load figures
  GainLimits gain_limits{};
  int shutdown_cycles = 50;
  hal::Nanos reset_drive_timeout = 300'000'000;  // drive fault resets before the core's reset              // wait this long for the drives to confirm the disable
};

// The configuration for parameter set `p` (the paper's defaults or a TOML file's).
inline NodeConfig make_node_config(const model::Parameters<double>& p) {
  NodeConfig c;
  c.controller = control::default_controller_config<double>(p);
  c.controller.period = c.period;
  const auto hi = control::default_controller_config<double>(p, kMaxGainBandwidthHz, kMaxGainDamping);
  for (std::size_t i = 0; i < 3; ++i) {
    c.gain_limits.kp_max[i] = hi.gains[i].kp;
    c.gain_limits.ki_max[i] = hi.gains[i].ki;
    c.gain_limits.kd_max[i] = hi.gains[i].kd;
  }
  canopen::MasterConfig& m = c.master;
  m.drive_count = 3;
  for (std::size_t i = 0; i < 3; ++i) {
    m.drives[i].node = static_cast<canopen::NodeId>(i + 1);
    m.drives[i].units.gear_ratio = p.drive[i].gear_ratio;
    m.drives[i].units.zero_offset = 0;  // theta = 0 at the home pose, where the drives power up
  }
  m.drive_params.encoder_pulses = static_cast<std::uint32_t>(p.encoder.counts_per_turn / 4);
  m.drive_params.current_limit_mA = static_cast<std::uint32_t>(std::lround(p.current_limit * 1000.0));
  m.drive_params.torque_constant_uNm_per_A =
      static_cast<std::uint32_t>(std::lround(p.motor.torque_constant * 1e6));
  return c;
}

}  // namespace hip::app
