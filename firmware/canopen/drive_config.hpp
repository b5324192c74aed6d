// firmware/canopen/drive_config.hpp: the start-up configuration of one EPOS4, as a table of SDO
// writes that the configurator executes one by one, reading every value back and comparing it
// (a drive that accepted a write but holds another value fails the start-up). Runs in NMT
// Pre-operational, where the EPOS4 accepts PDO mapping changes (CiA 301 7.4.7.x: a PDO is
// disabled through bit 31 of its COB-ID, its mapping count set to 0, entries written, count set,
// then re-enabled). The golden transcript tests/canopen/golden/startup.txt is this table on the
// wire. A write the drive refuses with "device state" (0x08000022: motor data while its power
// stage is on, a drive holding the joint by itself) is read back instead, and passes when the
// drive already holds the value. It first checks the drive's identity (read and compared, nothing
// written): 1000 device type CiA 402 servo drive, 1018:01 maxon's vendor id, 1018:02 the EPOS4's
// product code; a mismatch stops the start-up as an identity failure before anything is configured.
// Then it sets (see pdo_layout.hpp for the PDO budget; docs/epos4-facts.md sections 6 and 10):
//   6402 = 1 (the RE 40 is a brushed, phase-modulated DC motor), 3000:01 sensors = digital
//   incremental encoder 1 only (no Hall sensors on a DC motor), 3000:04 axis polarity,
//   3010:01/02 encoder pulses and type, 3001:01/02/04/05 nominal current, output current limit,
//   winding thermal time constant, torque constant, 3002:01/02 terminal R and L, 30A0:01/02
//   current-controller gains from R and L (current_loop_gains.hpp), 6076 rated torque (the base of
//   every per mille the master converts: written, read back),
//   6060 = 10 (CST), 60C2 = {1, -3} (1 ms interpolation period = the SYNC period),
//   1017 = drive heartbeat period, 1016:01 = controller node << 16 | consumer time,
//   605A = 6 (quick stop option: quick-stop ramp at 6085, then stay in Quick stop active, the
//   drive's own velocity loop holding zero speed on its own encoder with the power stage on),
//   6007 = 3 (on a communication error, the lost controller's heartbeat: the Quick stop command,
//   so with 605A = 6 the drive holds the joint by itself until a master enables it again),
//   RPDO1..4 and TPDO1..4 as in the layout, unused ones disabled, transmission types 1 / 255.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "firmware/canopen/cia301.hpp"
#include "firmware/canopen/cia402.hpp"
#include "firmware/canopen/current_loop_gains.hpp"
#include "firmware/canopen/epos4_objects.hpp"
#include "firmware/canopen/pdo_layout.hpp"
#include "firmware/canopen/sdo_client.hpp"

namespace hip::canopen {

struct ConfigStep {
  ObjectAddress object{};
  std::uint8_t size = 0;    // bytes (1, 2, 4)
  std::uint32_t value = 0;  // little-endian on the wire, `size` bytes
  bool check_only = false;  // identity: read and compare, never written
};

struct DriveConfigParams {
  NodeId controller_node = 0x7F;          // the controller's own node id (its heartbeat)
  std::uint16_t drive_heartbeat_ms = 10;  // 1017 on the drive
  // 1016:01 on the drive, watching the controller's 5 ms heartbeat (canopen_master.hpp). The
  // consumer time is the time a lost master's last torque acts open-loop, the joint coasting at
  // its speed, before the drive holds by itself (6007, 605A): the largest part of how far the
  // joint moves after a master loss, so it is short. 15 ms is the producer period plus two: one
  // lost heartbeat and the next one 5 ms late do not trip it. That margin (10 ms) is below the
  // 20 ms rule of thumb of docs/epos4-facts.md section 2: the master's heartbeat comes from its
  // own 1 kHz cycle, whose supervision (feedback_missing, cycle_overrun: node_config.hpp) faults
  // after at most 10 ms of a stalled cycle anyway.
  std::uint16_t drive_consumer_ms = 15;
  std::int8_t mode = static_cast<std::int8_t>(cia402::Mode::kCyclicSyncTorque);
  std::uint8_t interpolation_value = 1;      // 60C2:01
  std::int8_t interpolation_index = -3;      // 60C2:02: 10^-3 s
  std::uint8_t quick_stop_option = 6;        // 605A: ramp, then stay in quick stop active
  std::uint8_t abort_connection_option = 3;  // 6007: the quick stop command (605A reaction)
  // The drive expected on the bus (1000, 1018:01, 1018:02).
  std::uint32_t device_type = kDeviceTypeCia402Servo;
  std::uint32_t vendor_id = kMaxonVendorId;
  std::uint32_t product_code = kEpos4ProductCode;
  // Motor and encoder (maxon RE 40 24 V, MR 1024 CPT; docs/epos4-facts.md section 9). The
  // EPOS4 50/5 caps the nominal current at 5 A, below the RE 40's ~6 A, so
  // 6076 = 5000 mA x 30.2 mNm/A = 151 mNm.
  std::uint16_t motor_type = kMotorTypeBrushedDc;      // 6402
  std::uint32_t sensors = kSensorDigitalEncoder1;      // 3000:01
  std::uint32_t axis_misc = 0;                         // 3000:04 (bit 0: polarity inverted)
  std::uint32_t encoder_pulses = 1024;                 // 3010:01 (x 4 = quadrature counts per turn)
  std::uint16_t encoder_type = kEncoderTypeWithIndex;  // 3010:02 (the MR type L has an index)
  std::uint32_t nominal_current_mA = 5000;             // 3001:01
  std::uint32_t current_limit_mA = 15000;              // 3001:02
  std::uint16_t thermal_time_constant_ds = 428;        // 3001:04, 0.1 s: the winding's 42.8 s
  std::uint32_t torque_constant_uNm_per_A = 30200;     // 3001:05
  std::uint32_t resistance_mOhm = 299;                 // 3002:01
  std::uint16_t inductance_uH = 80;                    // 3002:02
  constexpr std::uint32_t rated_torque_uNm() const noexcept {  // 6076
    return static_cast<std::uint32_t>(std::uint64_t{nominal_current_mA} *
                                      torque_constant_uNm_per_A / 1000);
  }
  constexpr CurrentLoopGains current_gains() const noexcept {  // 30A0:01/02
    return current_loop_gains(resistance_mOhm * 1e-3, inductance_uH * 1e-6);
  }
  PdoLayout layout = kMinimalCstLayout;
};

inline constexpr std::size_t kMaxConfigSteps = 96;

struct ConfigTable {
  std::array<ConfigStep, kMaxConfigSteps> steps{};
  std::size_t count = 0;
  bool overflow = false;
};

// The table for drive `node`. Values that depend on the node id (COB-IDs) are filled in here.
ConfigTable build_drive_config(const DriveConfigParams& p, NodeId node) noexcept;

// The steps that remap one TPDO of drive `node` to `ch` (the same steps, in the same order, as
// that TPDO's part of build_drive_config), for a drive in NMT pre-operational.
ConfigTable build_tpdo_remap(const PdoChannel& ch, NodeId node) noexcept;

struct ConfigFailure {
  std::size_t step = 0;
  ObjectAddress object{};
  bool verifying = false;  // false: the write failed; true: the read-back failed/differed
  bool identity = false;   // an identity object (1000, 1018) read another value
  SdoError sdo = SdoError::kNone;
  SdoAbort abort = SdoAbort::kNone;
  std::uint32_t expected = 0;
  std::uint32_t read = 0;
  std::string_view what() const noexcept {
    if (sdo != SdoError::kNone)
      return sdo == SdoError::kServerAbort ? sdo_abort_name(abort) : sdo_error_name(sdo);
    if (identity) return "drive identity differs from the configured one (not the expected drive)";
    return "read-back differs from the written value";
  }
};

// Executes a ConfigTable through one SdoClient: write step i, read it back, compare, next.
class DriveConfigurator {
 public:
  enum class Status : std::uint8_t { kIdle, kRunning, kDone, kFailed };

  void start(const ConfigTable& table, SdoClient& sdo, hal::Nanos now) noexcept;
  // Call after feeding the SDO client (process/poll); issues the next request when one finished.
  Status advance(SdoClient& sdo, hal::Nanos now) noexcept;

  Status status() const noexcept { return status_; }
  const ConfigFailure& failure() const noexcept { return failure_; }
  std::size_t steps_done() const noexcept { return index_; }
  // Writes the drive refused with "device state" (power stage on) whose read-back matched.
  std::size_t kept_values() const noexcept { return kept_values_; }
  // Requests sent again after a timeout (see kTimeoutRetries).
  std::size_t timeouts_retried() const noexcept { return retried_; }

  // A request the drive did not answer in time is sent again, up to this many times per step: a
  // lost frame, or a drive busy for a moment (a stalled process, a bus burst), is not a
  // configuration error, and every step is idempotent (the same write, or a read). An answer that
  // refuses (an abort) is never retried: it is the drive's word. With the master's 50 ms SDO
  // timeout a drive may be silent for 150 ms within one step.
  static constexpr std::uint8_t kTimeoutRetries = 3;

 private:
  void issue(SdoClient& sdo, hal::Nanos now) noexcept;
  void fail_from(const SdoClient& sdo) noexcept;

  const ConfigTable* table_ = nullptr;
  std::size_t index_ = 0;
  bool verifying_ = false;
  bool refused_pending_ = false;  // the write was refused for the device state; reading back
  std::size_t kept_values_ = 0;
  std::uint8_t step_timeouts_ = 0;  // of the present request
  std::size_t retried_ = 0;
  Status status_ = Status::kIdle;
  ConfigFailure failure_{};
  ConfigFailure refused_{};
};

}  // namespace hip::canopen
