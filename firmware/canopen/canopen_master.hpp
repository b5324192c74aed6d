// firmware/canopen/canopen_master.hpp: the controller's CANopen master for up to 8 EPOS4 drives
// (3 on the hip joint), the one object the application talks to. CiA 301 (NMT, SYNC, SDO, PDO,
// heartbeat, EMCY) and CiA 402 (power state machine) from the master's side.
//
// API (call from the 1 kHz cycle, in this order; docs/DESIGN.md section 2):
//
//   CanopenMaster master(bus, config);       // fixed capacity, no allocation anywhere
//   master.start(now);                       // once: boot-up detection begins
//   every period, at t = k * period:
//     master.begin_cycle(now);     // late frames drained (counted, not used), missing TPDOs of
//                                  // the last cycle counted, freshness cleared, SYNC sent
//                                  // (when operational), controller heartbeat when due
//     master.collect(now, deadline);  // receives until every drive's TPDO for this SYNC
//                                  // arrived or the deadline passed (deadline <= now: poll)
//     for i: master.feedback(i)    // theta (rad), fresh, statusword/state, errors, counters
//     ... control step ...
//     master.set_targets(tau);     // motor-shaft torques, N*m (units.hpp; 0 is sent unless
//                                  // the drive is in Operation enabled with goal enabled)
//     master.end_cycle(now);       // RPDOs (torque every cycle, controlword on change), then
//                                  // the non-cyclic work: boot-up, configuration SDOs, NMT
//   commands (take effect in end_cycle): master.drive(i).enable(now), disable, quick_stop,
//   fault_reset (cia402_drive.hpp), per drive.
//
// Start-up: waits for each drive's boot-up (or its heartbeat; a drive that shows neither within
// boot_timeout gets NMT reset communication, boot_retries times), puts a running drive into
// pre-operational, runs the configuration table (drive_config.hpp) with read-back, reads the
// statusword once by SDO (it is event-driven afterwards, pdo_layout.hpp), then NMT start. Once all
// drives are started, phase() is kOperational and SYNC runs. A start-up failure stops in kFailed
// with error() naming the drive, the step, the object and the abort code.
// A drive that reboots while in use (its boot-up message seen, CiA 301 7.2.8.3.2.2: it lost its
// configuration and comes up pre-operational with its power stage off) is dropped from the cycle,
// counted in feedback(i).reboots, and configured again with the same table and read-back, SDO
// after the cyclic frames, while the others keep their cycle; then NMT start, and the drive is
// back in the cycle with the goal "switch on disabled": nothing re-enables it but a new request
// (the application keeps its safe mode until the user enables). A failed reconfiguration fails
// the master as at start-up.
// A master that starts while the drives are already running (a restarted controller) sees their
// heartbeats instead of boot-ups and takes them over: NMT enter pre-operational (which stops
// their PDOs), the same configuration, and the statusword read by SDO tells it whether a drive is
// in Fault (the application resets it) or still powered.
//
// Torque probe (pdo_layout.hpp): request_torque_probe(i) remaps drive i's TPDO1 to position +
// torque actual (6077), and request_torque_probe(kNoProbe) back; one drive at a time, so the cyclic
// load stays within its budget. Each remap takes that one drive out of the cycle: NMT enter
// pre-operational, the TPDO's mapping steps with read-back (build_tpdo_remap), the statusword read
// by SDO, NMT start. While it runs feedback(i).remapping is set (its TPDO1 is expected by no
// SYNC); the application asks for it only with the drives disabled and keeps them so until
// remapping() is false. A failed remap fails the master, as a failed reconfiguration does (the
// drive's TPDO1 mapping is then unknown). A drive that reboots comes back with the plain layout.
//
// Freshness: feedback(i).fresh is true only if TPDO1 (position) of the current SYNC arrived by the
// collect deadline; tpdo_missed counts every cycle where it did not, tpdo_late those that came
// after the deadline. A missing TPDO is never reused silently: theta keeps its last value but
// fresh is false. Statusword changes arrive event-driven (TPDO2) and are applied when received.
// SDO answers are held and served in end_cycle, after the RPDOs: an SDO exchange never queues a
// frame ahead of the cyclic ones (docs/DESIGN.md section 2, step 5).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "firmware/canopen/bus_load.hpp"
#include "firmware/canopen/cia402_drive.hpp"
#include "firmware/canopen/drive_config.hpp"
#include "firmware/canopen/emcy_consumer.hpp"
#include "firmware/canopen/heartbeat.hpp"
#include "firmware/canopen/nmt.hpp"
#include "firmware/canopen/pdo_codec.hpp"
#include "firmware/canopen/real.hpp"
#include "firmware/canopen/sdo_client.hpp"
#include "firmware/canopen/units.hpp"
#include "hal/can.hpp"

namespace hip::canopen {

inline constexpr std::size_t kMaxDrives = 8;

// units.counts_per_turn and units.rated_torque are overwritten from drive_params (4 x 3010:01 and
// 6076), i.e. from what the drive is configured to, so master and drive cannot disagree; gear
// ratio and zero offset are the master's own.
struct DriveSetup {
  NodeId node = 1;
  AxisUnits<Real> units{};  // Real: real.hpp
};

struct MasterConfig {
  std::array<DriveSetup, kMaxDrives> drives{{{1, {}}, {2, {}}, {3, {}}}};
  std::uint8_t drive_count = 3;
  DriveConfigParams drive_params{};  // what every drive is configured to
  // Our producer; the drives watch it (1016: 15 ms, drive_config.hpp). 5 ms so that their
  // consumer time can be short; a 1-byte frame every 5 ms is 1.3 % of a 1 Mbit/s bus at its
  // worst-case length (65 bits), out of the headroom bus_load.hpp leaves.
  std::uint16_t controller_heartbeat_ms = 5;
  std::uint16_t drive_heartbeat_timeout_ms = 50;  // our consumer of each drive's 1017
  hal::Nanos sdo_timeout = 50'000'000;
  hal::Nanos boot_timeout = 500'000'000;
  std::uint8_t boot_retries = 3;
  hal::Nanos transition_timeout = Cia402Drive::kDefaultTransitionTimeout;
  hal::Nanos controlword_resend = 10'000'000;  // re-send RPDO2 while a transition is pending
};

// The bus-load input (bus_load.hpp) of the drives and PDO layout of `m`, with SYNC every `period`
// at `bitrate` and `host_frames` host protocol frames per period. The master runs whatever period
// its caller cycles it at and never looks at the bit rate, so both come from the caller (the
// node's configuration, or hipctl busload's options): the one place the input is put together.
inline BusLoadInput bus_load_input(const MasterConfig& m, std::uint32_t bitrate, hal::Nanos period,
                                   std::uint32_t host_frames) noexcept {
  return BusLoadInput{bitrate, static_cast<std::uint32_t>(period / 1000), m.drive_count,
                      m.drive_params.layout, host_frames};
}

enum class MasterPhase : std::uint8_t { kIdle, kStartingUp, kOperational, kFailed };

enum class MasterError : std::uint8_t {
  kNone,
  kBadConfig,         // drive count, node ids or PDO layout unusable
  kBootTimeout,       // a drive never showed a boot-up or heartbeat
  kConfigFailed,      // an SDO of the configuration table failed (see config)
  kUnexpectedBootUp,  // not raised any more: a rebooted drive is configured again (kept: stable
                      // codes)
  kIdentityMismatch,  // 1000 / 1018 name another device than the configured one (see config)
};

constexpr std::string_view master_error_name(MasterError e) noexcept {
  switch (e) {
    case MasterError::kNone:
      return "none";
    case MasterError::kBadConfig:
      return "bad master configuration";
    case MasterError::kBootTimeout:
      return "drive boot-up not seen";
    case MasterError::kConfigFailed:
      return "drive configuration failed";
    case MasterError::kUnexpectedBootUp:
      return "drive rebooted while in use";
    case MasterError::kIdentityMismatch:
      return "drive identity mismatch";
  }
  return "unknown";
}

constexpr std::string_view master_phase_name(MasterPhase p) noexcept {
  switch (p) {
    case MasterPhase::kIdle:
      return "idle";
    case MasterPhase::kStartingUp:
      return "starting up";
    case MasterPhase::kOperational:
      return "operational";
    case MasterPhase::kFailed:
      return "failed";
  }
  return "unknown";
}

struct MasterErrorInfo {
  MasterError code = MasterError::kNone;
  std::uint8_t drive = 0;  // index into MasterConfig::drives
  NodeId node = 0;
  ConfigFailure config{};  // valid for kConfigFailed and kIdentityMismatch
  std::string_view name() const noexcept { return master_error_name(code); }
};

struct DriveFeedback {
  Real theta = 0;  // rad, link side (last received; check `fresh`)
  std::int32_t position_counts = 0;
  bool fresh = false;  // TPDO1 of this SYNC arrived by the deadline
  std::uint16_t statusword = 0;
  cia402::State state = cia402::State::kUnknown;
  hal::Nanos statusword_time = 0;
  NmtState nmt = NmtState::kBootUp;
  bool started = false;  // NMT start sent after a verified configuration
  bool heartbeat_lost = false;
  std::uint16_t last_emcy = 0;
  std::uint32_t emcy_count = 0;
  DriveErrorInfo error{};
  std::uint64_t tpdo_received = 0;
  std::uint64_t tpdo_missed = 0;     // cycles whose TPDO1 did not arrive by the deadline
  std::uint64_t tpdo_late = 0;       // TPDO1 that arrived after the deadline (also missed)
  std::uint64_t tpdo_duplicate = 0;  // a second TPDO1 within one cycle
  std::uint64_t pdo_errors = 0;      // length errors in TPDOs
  std::uint64_t statusword_updates = 0;
  std::uint64_t statusword_missed = 0;  // event-timer statusword TPDOs inferred lost from gaps
  std::uint64_t heartbeat_missed = 0;   // drive heartbeats inferred lost from gaps
  std::uint32_t reboots = 0;            // boot-ups seen after start-up (drive reconfigured)
  Real torque_actual =
      0;  // N*m, motor shaft, from 6077 (only while this drive is the torque probe)
  bool torque_fresh = false;  // torque_actual came with this SYNC's TPDO1
  bool remapping = false;     // the torque probe's remap of TPDO1 is running on this drive
};

struct MasterCounters {
  std::uint64_t cycles = 0;
  std::uint64_t syncs_sent = 0;
  std::uint64_t rpdos_sent = 0;
  std::uint64_t controlwords_sent = 0;
  std::uint64_t send_failures = 0;
  std::uint64_t frames_received = 0;
  std::uint64_t frames_unhandled = 0;
  std::uint64_t bus_errors = 0;
};

class CanopenMaster {
 public:
  CanopenMaster(hal::CanBus& bus, const MasterConfig& config) noexcept;

  void start(hal::Nanos now) noexcept;
  void begin_cycle(hal::Nanos now) noexcept;
  bool collect(hal::Nanos now, hal::Nanos deadline) noexcept;  // true: all TPDOs fresh
  void handle_frame(const hal::CanFrame& frame, hal::Nanos now) noexcept;
  void set_targets(std::span<const Real> tau) noexcept;
  void end_cycle(hal::Nanos now) noexcept;

  // NMT service (stop, pre-operational, reset node / communication) outside the start-up
  // sequence; node 0 addresses all. Returns false if the bus refused the frame.
  bool nmt(NmtCommand cmd, NodeId node) noexcept { return send(nmt_frame(cmd, node)); }
  Cia402Drive& drive(std::size_t i) noexcept { return slots_[i].cia402; }
  // Service access (1008, 100A, diagnostics) after the cyclic work: start a transfer here; the
  // master feeds it every frame and its timeout. Not for the cyclic path; idle during start-up.
  SdoClient& sdo(std::size_t i) noexcept { return slots_[i].sdo; }

  // Theta's zero (counts at theta = 0) of drive i, e.g. found by homing; applies from the next
  // TPDO on.
  void set_zero_offset(std::size_t i, std::int32_t counts) noexcept {
    slots_[i].setup.units.zero_offset = counts;
  }
  const AxisUnits<Real>& units(std::size_t i) const noexcept { return slots_[i].setup.units; }
  std::size_t drive_count() const noexcept { return count_; }
  const DriveFeedback& feedback(std::size_t i) const noexcept { return slots_[i].fb; }
  MasterPhase phase() const noexcept { return phase_; }
  bool operational() const noexcept { return phase_ == MasterPhase::kOperational; }
  bool all_enabled() const noexcept;
  bool all_fresh() const noexcept;
  const MasterErrorInfo& error() const noexcept { return error_; }
  const MasterCounters& counters() const noexcept { return counters_; }
  const ConfigTable& config_table(std::size_t i) const noexcept { return slots_[i].table; }
  // The torque probe (see the header): drive index, or kNoProbe. False if the index is out of range
  // or the layout's TPDO1 has no room for 6077.
  static constexpr int kNoProbe = -1;
  bool request_torque_probe(int drive) noexcept;
  int torque_probe() const noexcept { return probe_; }  // whose TPDO1 carries 6077 now
  int torque_probe_target() const noexcept { return probe_target_; }
  bool remapping() const noexcept;  // a remap is running, or one is still to come
  // `in` (bus_load_input) with the probe in force now: its drive's TPDO1 carries 6077 too, and
  // the host frame comes every kProbeHostFramePeriods periods (bus_load.hpp).
  BusLoadInput with_torque_probe(BusLoadInput in) const noexcept {
    in.probed_drives = probe_ >= 0 ? 1u : 0u;
    in.probe_layout = probe_layout_;
    in.host_frame_periods = probe_ >= 0 ? kProbeHostFramePeriods : 1u;
    return in;
  }

 private:
  enum class Boot : std::uint8_t { kWaiting, kConfiguring, kReadingStatus, kStarted, kFailed };

  struct Slot {
    DriveSetup setup{};
    SdoClient sdo;
    HeartbeatConsumer heartbeat{};
    EmcyConsumer emcy{};
    Cia402Drive cia402{};
    ConfigTable table{};
    DriveConfigurator configurator{};
    DriveFeedback fb{};
    Boot boot = Boot::kWaiting;
    bool bootup_seen = false;
    hal::Nanos boot_deadline = 0;
    std::uint8_t boot_tries = 0;
    std::uint8_t status_timeouts =
        0;  // the start-up statusword read's, retried as config steps are
    std::int16_t target_permille = 0;
    std::uint16_t last_cw = 0;
    bool cw_sent = false;
    hal::Nanos cw_time = 0;
    bool expect_tpdo = false;  // a SYNC went out that this drive must answer
    hal::Nanos last_status_frame = 0;
    bool status_frame_seen = false;
    hal::CanFrame sdo_rx{};  // SDO answer held until end_cycle: SDO runs after the PDOs
    bool sdo_rx_pending = false;
    Real rad_per_count = 0;  // setup.units.rad_per_count(), fixed once counts_per_turn is
    const PdoLayout* layout = nullptr;  // the PDOs this drive runs: the configured or the probe's
    const PdoLayout* next_layout = nullptr;  // what a running remap sets up
  };
  static constexpr std::uint8_t kNoSlot = 0xFF;

  void fail(MasterError e, std::size_t drive) noexcept;
  void restart_slot(Slot& s) noexcept;
  void drain(hal::Nanos now, bool late) noexcept;
  void startup_step(Slot& s, std::size_t i, hal::Nanos now) noexcept;
  void send_cyclic(Slot& s, hal::Nanos now) noexcept;
  void serve_sdo(Slot& s, hal::Nanos now) noexcept;
  bool send(const hal::CanFrame& f) noexcept;
  void schedule_remap(hal::Nanos now) noexcept;

  hal::CanBus* bus_;
  MasterConfig cfg_;
  std::size_t count_ = 0;
  std::array<Slot, kMaxDrives> slots_;
  SyncProducer sync_{};
  HeartbeatProducer heartbeat_{};
  MasterPhase phase_ = MasterPhase::kIdle;
  MasterErrorInfo error_{};
  MasterCounters counters_{};
  bool draining_late_ = false;
  PdoLayout probe_layout_{};  // with_torque_actual(the configured layout)
  bool probe_available_ = false;
  ConfigTable remap_table_{};  // the running remap's steps (one remap at a time)
  int probe_ = kNoProbe, probe_target_ = kNoProbe;
  bool layout_valid_ = false;  // the constructor's checks passed: the codec's checks are done
  std::array<std::uint8_t, kMaxNodeId + 1> slot_of_node_{};  // node id -> slot, kNoSlot if none
};

}  // namespace hip::canopen
