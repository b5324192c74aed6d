// firmware/app/drive_binding.hpp: the seam between the CANopen master's view of a drive and the
// control core's: DriveFeedback (freshness, statusword state, EMCY, heartbeat) -> AxisFeedback,
// and the controller's DriveRequest -> the master's CiA 402 goals.
//
// Three things the plain mapping would get wrong (the third: communication EMCYs, below):
//  - EMCY: the master keeps the last non-zero EMCY code forever (an error-reset EMCY 0x0000 is
//    not a fault); the controller wants "an EMCY since the last reset". So the binding remembers
//    the drive's EMCY count at each accepted fault reset and reports the code only when a newer
//    EMCY has arrived.
//  - goals: Cia402Drive::set_goal() clears the drive's error and restarts its transition timer,
//    so a goal is set only when the controller's request changes, never every cycle. A fault
//    reset that timed out (the cause was still present) is retried while the controller still
//    asks for it, one attempt per transition timeout.
#pragma once

#include <array>
#include <cstdint>

#include "firmware/app/real.hpp"
#include "firmware/canopen/canopen_master.hpp"
#include "firmware/control/controller_io.hpp"

namespace hip::app {

constexpr control::DriveStatus drive_status(const canopen::DriveFeedback& fb) noexcept {
  using canopen::cia402::State;
  if (!fb.started) return control::DriveStatus::kUnknown;
  switch (fb.state) {
    case State::kNotReadyToSwitchOn:
    case State::kSwitchOnDisabled:
    case State::kReadyToSwitchOn:
    case State::kSwitchedOn:
      return control::DriveStatus::kDisabled;
    case State::kOperationEnabled:
      return control::DriveStatus::kEnabled;
    case State::kQuickStopActive:
      return control::DriveStatus::kQuickStop;
    case State::kFaultReactionActive:
    case State::kFault:
      return control::DriveStatus::kFault;
    case State::kUnknown:
      break;
  }
  return control::DriveStatus::kUnknown;
}

// A communication EMCY (0x81xx: CAN overrun, error passive, heartbeat error, bus off) reports
// the drive's link, not a fault of the drive: the drive's own reaction is 6007's (with 605A = 6 it
// holds the joint in Quick stop active), or with 6007 = 1 a Fault that the statusword shows
// (drive_status_fault). Passed on as drive_emcy, whose reaction is disable, it would switch off
// the drives that hold the joint after a stall of the master.
constexpr bool is_drive_fault_emcy(std::uint16_t code) noexcept {
  return code != 0 && (code & 0xFF00) != 0x8100;
}

// True when the drive's power stage is off (what a clean shutdown waits for).
constexpr bool power_stage_off(const canopen::DriveFeedback& fb) noexcept {
  using canopen::cia402::State;
  return !fb.started || fb.state == State::kSwitchOnDisabled ||
         fb.state == State::kReadyToSwitchOn || fb.state == State::kFault ||
         fb.state == State::kNotReadyToSwitchOn;
}

class DriveBinding {
 public:
  void feedback(const canopen::CanopenMaster& m,
                std::array<control::AxisFeedback<Real>, 3>& axes) const noexcept {
    for (std::size_t i = 0; i < 3 && i < m.drive_count(); ++i) {
      const canopen::DriveFeedback& fb = m.feedback(i);
      control::AxisFeedback<Real>& a = axes[i];
      a.theta = fb.theta;
      a.fresh = fb.fresh || fb.remapping;  // a planned remap, power stage off (capture_service)
      a.drive = drive_status(fb);
      a.statusword = fb.statusword;
      a.emcy_code = fb.emcy_count > emcy_base_[i] && is_drive_fault_emcy(fb.last_emcy)
                        ? fb.last_emcy
                        : std::uint16_t{0};
      a.heartbeat_ok = !fb.heartbeat_lost;
      a.current_valid = false;  // the minimal CST layout carries no current (pdo_layout.hpp)
      a.current = 0;
    }
  }

  // After each step: the EMCYs the controller has seen. Before a step that carries a fault reset:
  // those are cleared (set before the step, since the core's reset and its next supervisor check
  // happen within that one step; an EMCY that arrived this very cycle still counts as new).
  void note_seen(const canopen::CanopenMaster& m) noexcept {
    for (std::size_t i = 0; i < 3 && i < m.drive_count(); ++i)
      emcy_seen_[i] = m.feedback(i).emcy_count;
  }
  void clear_seen_emcy() noexcept { emcy_base_ = emcy_seen_; }

  void apply(canopen::CanopenMaster& m, std::size_t i, control::DriveRequest r,
             hal::Nanos now) noexcept {
    canopen::Cia402Drive& d = m.drive(i);
    if (r == last_[i]) {
      if (r == control::DriveRequest::kFaultReset &&
          d.error().code == canopen::DriveError::kFaultResetTimeout)
        d.fault_reset(now);
      return;
    }
    last_[i] = r;
    switch (r) {
      case control::DriveRequest::kEnable:
        d.enable(now);
        break;
      case control::DriveRequest::kDisable:
        d.disable_voltage(now);
        break;
      case control::DriveRequest::kQuickStop:
        d.quick_stop(now);
        break;
      case control::DriveRequest::kFaultReset:
        d.fault_reset(now);
        break;
    }
  }

  // Forgets the requests applied: the next apply() of each drive takes effect even if it repeats
  // the last (someone else, the homing sequence, set the drives' goals meanwhile).
  void forget() noexcept {
    for (auto& r : last_) r = static_cast<control::DriveRequest>(0xFF);
  }

  // Fault reset of every drive in Fault, outside the controller's requests (the node does it
  // before it passes a host fault reset to the core: controller_node.hpp). True if any was.
  bool reset_faulted(canopen::CanopenMaster& m, hal::Nanos now) noexcept {
    bool any = false;
    for (std::size_t i = 0; i < 3 && i < m.drive_count(); ++i) {
      if (drive_status(m.feedback(i)) != control::DriveStatus::kFault) continue;
      m.drive(i).fault_reset(now);
      any = true;
    }
    return any;
  }
  static bool any_faulted(const canopen::CanopenMaster& m) noexcept {
    for (std::size_t i = 0; i < 3 && i < m.drive_count(); ++i)
      if (drive_status(m.feedback(i)) == control::DriveStatus::kFault) return true;
    return false;
  }

 private:
  std::array<std::uint32_t, 3> emcy_base_{}, emcy_seen_{};
  // The master's drives start with the goal "switch on disabled", which is kDisable.
  std::array<control::DriveRequest, 3> last_{control::DriveRequest::kDisable,
                                             control::DriveRequest::kDisable,
                                             control::DriveRequest::kDisable};
};

}  // namespace hip::app
