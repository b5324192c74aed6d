// firmware/control/mode_machine.hpp: the controller's operating modes and which host request
// each mode accepts. A refused request gets a stable reason the host protocol reports.
//
//   boot --(first step)--> configuring --(drives configured)--> ready (drives disabled)
//   configuring --(drives configured, zero offsets unknown)--> homing required
//   homing required / ready --home--> homing --(offsets found)--> enabled (holding)
//   (firmware/app/homing_sequence.hpp runs the drives meanwhile; a homing fault ends in fault,
//   and its reset returns to homing required while the offsets are still unknown)
//   ready --enable--> [enable pending] --(all drives Operation enabled)--> enabled (holding)
//   enabled --move / trajectory / jog--> moving --(motion done, or stop)--> enabled
//   enabled --disable--> ready
//   any --(a fault latches, incl. e-stop)--> fault --reset--> ready (or enabled: see below)
// A fault is left only by an explicit reset, never by itself. After a reset the mode is ready
// (drives disabled), except when every latched fault had the hold reaction: the drives never
// left Operation enabled, so the reset returns to enabled and holds where it stopped.
#pragma once

#include <cstdint>
#include <string_view>

namespace hip::control {

enum class Mode : std::uint8_t {
  kBoot = 0,
  kConfiguring = 1,
  kReady = 2,
  kEnabled = 3,
  kMoving = 4,
  kFault = 5,
  kHomingRequired = 6,  // the encoders' zero offsets are unknown: only home, disable, e-stop
  kHoming = 7,          // the homing sequence runs the drives
};

constexpr std::string_view mode_name(Mode m) noexcept {
  switch (m) {
    case Mode::kBoot:
      return "boot";
    case Mode::kConfiguring:
      return "configuring";
    case Mode::kReady:
      return "ready";
    case Mode::kEnabled:
      return "enabled";
    case Mode::kMoving:
      return "moving";
    case Mode::kFault:
      return "fault";
    case Mode::kHomingRequired:
      return "homing_required";
    case Mode::kHoming:
      return "homing";
  }
  return "unknown";
}

// The controller's commands: the one vocabulary of the core (the host protocol's wire numbers,
// host_protocol.hpp's Command, are mapped to these once, in firmware/app/host_command_map.hpp).
enum class CommandType : std::uint8_t {
  kNone = 0,
  kEnable,
  kDisable,
  kReset,
  kEmergencyStop,
  kStop,      // end the current motion smoothly
  kMoveTo,    // target q
  kRunPaper,  // approach + eq. 36 (8 s) + stop
  kRunTable,  // approach + the loaded table + stop
  kJog,       // start jogging (later setpoints while jogging are not commands)
  kHome,      // run the homing sequence (the application runs it: firmware/app/homing_sequence.hpp)
};

constexpr std::string_view command_name(CommandType c) noexcept {
  switch (c) {
    case CommandType::kNone:
      return "none";
    case CommandType::kEnable:
      return "enable";
    case CommandType::kDisable:
      return "disable";
    case CommandType::kReset:
      return "reset";
    case CommandType::kEmergencyStop:
      return "emergency_stop";
    case CommandType::kStop:
      return "stop";
    case CommandType::kMoveTo:
      return "move_to";
    case CommandType::kRunPaper:
      return "run_paper";
    case CommandType::kRunTable:
      return "run_table";
    case CommandType::kJog:
      return "jog";
    case CommandType::kHome:
      return "home";
  }
  return "unknown";
}

// A command that starts a motion (a planned move, a trajectory, a jog). No default: a new command
// must say here whether it moves the joint, or the build fails (-Wswitch, -Werror).
constexpr bool starts_motion(CommandType c) noexcept {
  switch (c) {
    case CommandType::kMoveTo:
    case CommandType::kRunPaper:
    case CommandType::kRunTable:
    case CommandType::kJog:
      return true;
    case CommandType::kNone:
    case CommandType::kEnable:
    case CommandType::kDisable:
    case CommandType::kReset:
    case CommandType::kEmergencyStop:
    case CommandType::kStop:
    case CommandType::kHome:
      return false;
  }
  return false;
}

// Why a request was refused. Stable numbers: part of the host protocol's reply.
enum class Refusal : std::uint8_t {
  kNone = 0,
  kNotConfigured = 1,  // boot / configuring: the drives are not ready yet
  kNotEnabled = 2,     // motion requested while disabled
  kAlreadyEnabled = 3,
  kFaultActive = 4,        // reset first
  kNotInFault = 5,         // reset without a fault
  kBusy = 6,               // a motion is running: stop it first
  kNotMoving = 7,          // stop without a motion
  kOutOfWorkspace = 8,     // the target or a planned sample lies outside the workspace limits
  kNearSingularity = 9,    // a planned sample comes closer than the singularity margin
  kTooFast = 10,           // a planned sample needs a motor faster than the speed limit
  kInfeasible = 11,        // the limits admit no plan (e.g. the junction velocity exceeds them)
  kNoTable = 12,           // run table without a loaded table
  kInvalidArgument = 13,   // non-finite or out-of-range numbers
  kEnablePending = 14,     // enable already in progress
  kDurationTooShort = 15,  // a move's requested duration breaks the velocity/acceleration limits
  kHomingRequired = 16,    // motion or enable before the zero offsets are known: home first
};

constexpr std::string_view refusal_name(Refusal r) noexcept {
  switch (r) {
    case Refusal::kNone:
      return "none";
    case Refusal::kNotConfigured:
      return "not_configured";
    case Refusal::kNotEnabled:
      return "not_enabled";
    case Refusal::kAlreadyEnabled:
      return "already_enabled";
    case Refusal::kFaultActive:
      return "fault_active";
    case Refusal::kNotInFault:
      return "not_in_fault";
    case Refusal::kBusy:
      return "busy";
    case Refusal::kNotMoving:
      return "not_moving";
    case Refusal::kOutOfWorkspace:
      return "out_of_workspace";
    case Refusal::kNearSingularity:
      return "near_singularity";
    case Refusal::kTooFast:
      return "too_fast";
    case Refusal::kInfeasible:
      return "infeasible";
    case Refusal::kNoTable:
      return "no_table";
    case Refusal::kInvalidArgument:
      return "invalid_argument";
    case Refusal::kEnablePending:
      return "enable_pending";
    case Refusal::kDurationTooShort:
      return "duration_too_short";
    case Refusal::kHomingRequired:
      return "homing_required";
  }
  return "unknown";
}

// Mode-level admission of a command (the controller adds motion-specific checks afterwards).
// enable_pending: an enable is in progress in the ready mode.
constexpr Refusal admit(Mode m, CommandType c, bool enable_pending = false) noexcept {
  using C = CommandType;
  if (c == C::kNone) return Refusal::kInvalidArgument;
  if (c == C::kEmergencyStop) return Refusal::kNone;  // always, in every mode
  if (c == C::kHome) {                                // only with the drives disabled and no fault
    if (m == Mode::kHomingRequired || (m == Mode::kReady && !enable_pending)) return Refusal::kNone;
    if (m == Mode::kBoot || m == Mode::kConfiguring) return Refusal::kNotConfigured;
    if (m == Mode::kFault) return Refusal::kFaultActive;
    if (m == Mode::kReady) return Refusal::kEnablePending;
    return Refusal::kBusy;  // enabled, moving, homing: disable (or wait) first
  }
  switch (m) {
    case Mode::kBoot:
    case Mode::kConfiguring:
      return Refusal::kNotConfigured;
    case Mode::kHomingRequired:
      if (c == C::kDisable) return Refusal::kNone;
      if (c == C::kReset) return Refusal::kNotInFault;
      if (c == C::kStop) return Refusal::kNotMoving;
      return Refusal::kHomingRequired;  // enable, move, trajectory, jog
    case Mode::kHoming:
      if (c == C::kDisable) return Refusal::kNone;  // aborts the homing
      if (c == C::kReset) return Refusal::kNotInFault;
      return Refusal::kBusy;
    case Mode::kFault:
      if (c == C::kReset || c == C::kDisable) return Refusal::kNone;
      return Refusal::kFaultActive;
    case Mode::kReady:
      if (c == C::kEnable) return enable_pending ? Refusal::kEnablePending : Refusal::kNone;
      if (c == C::kDisable) return Refusal::kNone;  // also cancels a pending enable
      if (c == C::kReset) return Refusal::kNotInFault;
      if (c == C::kStop) return Refusal::kNotMoving;
      return Refusal::kNotEnabled;
    case Mode::kEnabled:
      if (c == C::kEnable) return Refusal::kAlreadyEnabled;
      if (c == C::kReset) return Refusal::kNotInFault;
      if (c == C::kStop) return Refusal::kNotMoving;
      return Refusal::kNone;  // disable, move, trajectory, jog
    case Mode::kMoving:
      if (c == C::kStop) return Refusal::kNone;
      if (c == C::kEnable) return Refusal::kAlreadyEnabled;
      if (c == C::kReset) return Refusal::kNotInFault;
      return Refusal::kBusy;  // disable while moving, or a second motion: stop first
  }
  return Refusal::kInvalidArgument;
}

}  // namespace hip::control
