// firmware/app/homing_sequence.cpp: the phases of the homing sequence (homing_sequence.hpp).
#include "firmware/app/homing_sequence.hpp"

#include <algorithm>
#include <cmath>

#include "firmware/canopen/cia402.hpp"
#include "firmware/canopen/epos4_objects.hpp"

namespace hip::app {
namespace {

namespace od = canopen::od;
namespace sw = canopen::cia402::sw;
using control::FaultCode;

constexpr double kTwoPi = 6.283185307179586;
constexpr std::int8_t kCstMode = 10;
constexpr std::int8_t kHomingMode = 6;
// A change of the counter by more than this in one cycle is the drive's re-zeroing (the searches
// run at a fraction of a count per cycle).
constexpr std::int64_t kShiftJump = 5;
// Homing attained must show in this many cycles' feedback before the counter is read as shifted.
constexpr int kSettleCycles = 5;
constexpr hal::Nanos kEnableTimeout = 1'000'000'000;
// Cycles without an SDO frame on the bus before the next transfer starts (see take_sdo_slot).
constexpr int kSdoQuietCycles = 2;

std::uint32_t rpm(double rad_s_link, double ratio) noexcept {
  const double v = std::abs(rad_s_link) * ratio * 60.0 / kTwoPi;
  return static_cast<std::uint32_t>(std::max(1.0, std::round(v)));
}

}  // namespace

HomingPlan make_homing_plan(const model::HomingParameters<double>& h, int counts_per_turn,
                            const std::array<double, 3>& gear_ratio) noexcept {
  HomingPlan plan;
  plan.axis_timeout = static_cast<hal::Nanos>(std::llround(h.axis_timeout * 1e9));
  for (std::size_t i = 0; i < 3; ++i) {
    HomingAxisPlan& a = plan.axis[i];
    const double n = gear_ratio[i];
    const double counts_per_rad = counts_per_turn * n / kTwoPi;  // at the link
    a.method = static_cast<std::int8_t>(h.method);
    a.switch_speed_rpm = rpm(h.switch_speed, n);
    a.zero_speed_rpm = rpm(h.zero_speed, n);
    a.acceleration_rpm_s = rpm(h.acceleration, n);
    a.current_threshold_mA =
        static_cast<std::uint16_t>(std::clamp(std::lround(h.current_threshold * 1e3), 1L, 65535L));
    const double reference = model::homing_reference_angle(h, static_cast<int>(i), n);
    // The encoder's count of the reference's motor angle (its floor, as the counter quantises).
    a.reference_counts = static_cast<std::int64_t>(std::floor(reference * counts_per_rad + 1e-9));
    a.search_direction = (h.method == -1 || h.method == -3)   ? 1
                         : (h.method == -2 || h.method == -4) ? -1
                                                              : 0;
    a.check_trip = h.method == -1 || h.method == -2;
    const double stop = a.search_direction > 0 ? h.stops.upper[i] : h.stops.lower[i];
    a.trip_to_reference = std::llround(a.search_direction * (stop - reference) * counts_per_rad);
    a.tolerance_counts = std::llround(h.stop_tolerance * counts_per_rad);
    a.max_travel_counts =
        std::llround((h.stops.upper[i] - h.stops.lower[i] + h.stop_tolerance) * counts_per_rad);
  }
  return plan;
}

HomingPlans make_homing_plans(const model::HomingParameters<double>& h, int counts_per_turn,
                              const std::array<double, 3>& gear_ratio) noexcept {
  HomingPlans plans;
  for (std::size_t k = 0; k < kPlannedHomingMethods.size(); ++k) {
    model::HomingParameters<double> with = h;
    with.method = kPlannedHomingMethods[k];
    plans.by_method[k] = make_homing_plan(with, counts_per_turn, gear_ratio);
    if (kPlannedHomingMethods[k] == h.method) plans.configured = k;
  }
  return plans;
}

void HomingSequence::start(const HomingPlan& plan, hal::Nanos now) noexcept {
  plan_ = plan;
  sdo_quiet_ = 0;
  phase_ = Phase::kConfigure;
  fault_ = FaultCode::kNone;
  fault_axis_ = control::kAllAxes;
  sdo_step_ = {};
  axis_ = 0;
  axis_started_ = false;
  t_start_ = now;
  t_end_ = 0;
  trip_distance_ = {};
}

void HomingSequence::fail(FaultCode c, std::size_t axis, hal::Nanos now) noexcept {
  fault_ = c;
  fault_axis_ = axis < 3 ? static_cast<std::uint8_t>(axis) : control::kAllAxes;
  phase_ = Phase::kRestore;
  sdo_step_ = {};
  t_end_ = now;
}

void HomingSequence::abort(hal::Nanos now) noexcept {
  if (driving()) fail(FaultCode::kNone, 3, now);
}

bool HomingSequence::sdo_ready(canopen::CanopenMaster& m, std::size_t i, hal::Nanos now) noexcept {
  canopen::SdoClient& sdo = m.sdo(i);
  if (sdo.busy()) return false;
  // Only a transfer of this sequence counts (the master's own start-up reads came before).
  if (sdo.state() == canopen::SdoState::kFailed && phase_ != Phase::kRestore && sdo_step_[i] > 0) {
    fail(FaultCode::kHomingDriveError, i, now);
    return false;
  }
  return true;
}

// The cyclic exchange (SYNC, three TPDOs, three RPDOs: 565 bits worst case) and the host frame
// leave about 300 bit times of a 1 ms period at 1 Mbit/s: one SDO request and its response
// (135 bits each), no more. The request goes out after the period's RPDOs, so its response
// arrives while the next period's SYNC and TPDOs are due and can hold the last TPDO past the
// collection deadline; two transfers at once (three drives configured in parallel) held it there
// period after period until feedback_missing tripped. So the sequence starts one transfer at a
// time across all drives, and only after a cycle without one: a late TPDO then never comes in two
// periods in a row, well inside the supervisor's tolerance (supervisor.hpp: tpdo_missing_cycles).
bool HomingSequence::take_sdo_slot() noexcept {
  if (sdo_quiet_ < kSdoQuietCycles) return false;
  sdo_quiet_ = 0;
  return true;
}

bool HomingSequence::configure_write(canopen::SdoClient& sdo, std::size_t i, int step,
                                     hal::Nanos now) noexcept {
  const HomingAxisPlan& a = plan_.axis[i];
  switch (step) {
    case 0:
      return sdo.download_u32(od::kHomingMethod, static_cast<std::uint8_t>(a.method), 1, now);
    case 1:
      return sdo.download_u32(od::kHomingSwitchSpeed, a.switch_speed_rpm, 4, now);
    case 2:
      return sdo.download_u32(od::kHomingZeroSpeed, a.zero_speed_rpm, 4, now);
    case 3:
      return sdo.download_u32(od::kHomingAcceleration, a.acceleration_rpm_s, 4, now);
    case 4:
      return sdo.download_u32(od::kHomingCurrentThreshold, a.current_threshold_mA, 2, now);
    case 5:
      return sdo.download_u32(od::kHomeOffset, static_cast<std::uint32_t>(a.home_offset), 4, now);
    case 6:
      return sdo.download_u32(od::kModesOfOperation, static_cast<std::uint8_t>(kHomingMode), 1,
                              now);
    default:
      return false;
  }
}

void HomingSequence::step(canopen::CanopenMaster& m, hal::Nanos now) noexcept {
  const std::size_t n = std::min<std::size_t>(3, m.drive_count());
  bool any_busy = false;
  for (std::size_t i = 0; i < n; ++i) any_busy = any_busy || m.sdo(i).busy();
  sdo_quiet_ = any_busy ? 0 : std::min(sdo_quiet_ + 1, kSdoQuietCycles);
  switch (phase_) {
    case Phase::kConfigure: {
      bool all = true;
      for (std::size_t i = 0; i < n; ++i) {
        if (sdo_step_[i] > 6) continue;
        all = false;
        if (!sdo_ready(m, i, now) || !take_sdo_slot()) continue;
        if (configure_write(m.sdo(i), i, sdo_step_[i], now)) ++sdo_step_[i];
      }
      if (phase_ != Phase::kConfigure) return;  // an SDO failed
      // The last write is confirmed once its client is idle again.
      for (std::size_t i = 0; i < n && all; ++i) all = sdo_ready(m, i, now) && sdo_step_[i] > 6;
      if (phase_ != Phase::kConfigure || !all) return;
      for (std::size_t i = 0; i < n; ++i) {
        m.drive(i).set_operation_bits(0);
        m.drive(i).enable(now);
      }
      phase_ = Phase::kEnable;
      axis_t0_ = now;
      return;
    }
    case Phase::kEnable: {
      bool all = true;
      for (std::size_t i = 0; i < n; ++i)
        all = all && m.feedback(i).state == canopen::cia402::State::kOperationEnabled;
      if (all) {
        phase_ = Phase::kHome;
        axis_ = 0;
        axis_started_ = false;
      } else if (now - axis_t0_ > kEnableTimeout) {
        fail(FaultCode::kHomingTimeout, 3, now);
      }
      return;
    }
    case Phase::kHome:
      // A drive that leaves Operation enabled (its own quick stop on a lost controller heartbeat,
      // a fault) has stopped searching or holding: the homing cannot end well, so it ends now
      // with that drive named instead of at the axis timeout.
      for (std::size_t i = 0; i < n; ++i)
        if (m.feedback(i).state != canopen::cia402::State::kOperationEnabled)
          return fail(FaultCode::kHomingDriveError, i, now);
      home_axis(m, now);
      if (phase_ == Phase::kHome && axis_ >= n) {
        phase_ = Phase::kFinish;
        sdo_step_ = {};
      }
      return;
    case Phase::kFinish: {
      bool all = true;
      for (std::size_t i = 0; i < n; ++i) {
        if (sdo_step_[i] >= 3) continue;
        all = false;
        if (!sdo_ready(m, i, now)) continue;
        canopen::SdoClient& sdo = m.sdo(i);
        if (sdo_step_[i] < 2 && !take_sdo_slot()) continue;
        if (sdo_step_[i] == 0) {
          if (sdo.upload(od::kHomePosition, now)) sdo_step_[i] = 1;
        } else if (sdo_step_[i] == 1) {
          const auto home = static_cast<std::int32_t>(sdo.data_u32());
          const HomingAxisPlan& a = plan_.axis[i];
          zero_[i] = static_cast<std::int32_t>(home - a.home_offset - a.reference_counts);
          if (sdo.download_u32(od::kModesOfOperation, static_cast<std::uint8_t>(kCstMode), 1, now))
            sdo_step_[i] = 2;
        } else {
          sdo_step_[i] = 3;
        }
      }
      if (phase_ != Phase::kFinish || !all) return;
      for (std::size_t i = 0; i < n; ++i) m.set_zero_offset(i, zero_[i]);
      phase_ = Phase::kDone;
      t_end_ = now;
      return;
    }
    case Phase::kRestore: {
      bool all = true;
      for (std::size_t i = 0; i < n; ++i) {
        m.drive(i).set_operation_bits(0);
        if (sdo_step_[i] >= 2) continue;
        all = false;
        if (m.sdo(i).busy()) continue;
        if (sdo_step_[i] == 0) {
          if (!take_sdo_slot()) continue;
          if (m.sdo(i).download_u32(od::kModesOfOperation, static_cast<std::uint8_t>(kCstMode), 1,
                                    now))
            sdo_step_[i] = 1;
        } else {
          sdo_step_[i] = 2;  // done or failed: nothing more to try
        }
      }
      if (all) phase_ = Phase::kFailed;
      return;
    }
    default:
      return;
  }
}

void HomingSequence::home_axis(canopen::CanopenMaster& m, hal::Nanos now) noexcept {
  const std::size_t i = axis_;
  const HomingAxisPlan& a = plan_.axis[i];
  const canopen::DriveFeedback& fb = m.feedback(i);
  const std::int64_t pos = fb.position_counts;
  if (!axis_started_) {
    m.drive(i).set_operation_bits(canopen::cia402::cw::kHomingStart);
    axis_started_ = true;
    axis_t0_ = now;
    start_pos_ = extreme_ = prev_pos_ = rest_pos_ = pos;
    have_prev_ = false;
    attained_cycles_ = 0;
    shifted_ = false;
    return;
  }
  if (now - axis_t0_ > plan_.axis_timeout) return fail(FaultCode::kHomingTimeout, i, now);
  if (fb.statusword & sw::kHomingError) return fail(FaultCode::kHomingDriveError, i, now);
  const bool attained =
      (fb.statusword & sw::kHomingAttained) && (fb.statusword & sw::kTargetReached);
  if (fb.fresh) {
    if (have_prev_ && !shifted_ && std::abs(pos - prev_pos_) > kShiftJump) {
      shifted_ = true;
      rest_pos_ = prev_pos_;
    }
    if (!shifted_ && !attained) {
      if (a.search_direction * (pos - extreme_) > 0) extreme_ = pos;
      if (std::abs(pos - start_pos_) > a.max_travel_counts)
        return fail(FaultCode::kHomingStopNotFound, i, now);
      // Back from the turning point towards the index: after a trip at the stop the index comes
      // within trip_to_reference. Further without it, the threshold tripped short of the stop
      // (the index lies behind the start; the search would run into the opposite stop).
      if (a.check_trip &&
          a.search_direction * (extreme_ - pos) > a.trip_to_reference + a.tolerance_counts)
        return fail(FaultCode::kHomingThresholdEarly, i, now);
      rest_pos_ = pos;
    }
    prev_pos_ = pos;
    have_prev_ = true;
  }
  if (!attained) return;
  if (++attained_cycles_ < kSettleCycles && !shifted_) return;
  // The search's turning point against the reference (the rest position less the offset move),
  // both in the counter before the drive re-zeroed it.
  const std::int64_t distance = a.search_direction * (extreme_ - (rest_pos_ - a.home_offset));
  trip_distance_[i] = distance;
  if (a.check_trip) {
    if (distance < a.trip_to_reference - a.tolerance_counts)
      return fail(FaultCode::kHomingThresholdEarly, i, now);
    if (distance > a.trip_to_reference + a.tolerance_counts)
      return fail(FaultCode::kHomingStopNotFound, i, now);
  }
  m.drive(i).set_operation_bits(0);
  ++axis_;
  axis_started_ = false;
}

}  // namespace hip::app
