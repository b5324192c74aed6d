// firmware/port/stm32f405/selftest/cycle_io.hpp: what the self-test hands the cycle under test
// each step and what it takes back. Any cycle with
//   void reset(const Vec3<S>& theta0);
//   CycleOutput<S> step(const CycleInput<S>& in);
// runs in SelfTest (selftest_scenario.hpp); cycle_under_test.hpp picks which one.
#pragma once

#include <cstdint>

#include "firmware/model/parameters.hpp"

namespace hip::port::selftest {

template <typename S>
using Vec3 = model::Vec3<S>;

inline constexpr double kCyclePeriodS = 1e-3;  // the 1 kHz cycle

template <typename S>
struct CycleInput {
  std::uint32_t step = 0;           // k: the cycle's index, t = k * period
  Vec3<S> theta = Vec3<S>::Zero();  // measured motor angles (link side), rad
};

enum class CycleStatus : std::uint8_t { kOk, kIkFailed, kNearSingular, kControllerFault };

template <typename S>
struct CycleOutput {
  Vec3<S> tau = Vec3<S>::Zero();      // motor torque commands, N m
  Vec3<S> theta_d = Vec3<S>::Zero();  // where the motors should be, rad
  CycleStatus status = CycleStatus::kOk;
};

}  // namespace hip::port::selftest
