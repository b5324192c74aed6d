// firmware/control/telemetry.hpp: the record the controller emits every cycle (the application
// pushes it into a TelemetryRing and the host protocol samples it at the bus budget's rate).
// Fixed size, trivially copyable, SI units; timing in ns as measured by the application.
#pragma once

#include <array>
#include <cstdint>

#include "firmware/control/fault_codes.hpp"
#include "firmware/control/mode_machine.hpp"
#include "firmware/control/trajectory_player.hpp"

namespace hip::control {

template <typename S>
struct TelemetryRecord {
  std::uint64_t cycle = 0;
  std::int64_t now_ns = 0;
  Mode mode = Mode::kBoot;
  MotionPhase phase = MotionPhase::kIdle;
  FaultReaction reaction = FaultReaction::kNone;
  std::uint8_t fault_count = 0;
  FaultCode first_fault = FaultCode::kNone;         // the oldest latched fault
  std::array<S, 3> q_desired{}, q_estimate{};       // rad
  std::array<S, 3> theta_desired{}, theta{};        // rad (joint side)
  std::array<S, 3> thetadot_desired{}, thetadot{};  // rad/s
  std::array<S, 3> torque{}, torque_feedforward{};  // N*m at the motor shaft
  S a_margin = S(0), b_margin = S(0);
  std::uint8_t fk_iterations = 0;
  // Timing summary (running statistics, CycleTiming).
  std::int64_t control_ns_max = 0, control_ns_p99 = 0;
  std::int64_t jitter_ns_max = 0, jitter_ns_p99 = 0;
  std::uint32_t deadline_misses = 0;
};

}  // namespace hip::control
