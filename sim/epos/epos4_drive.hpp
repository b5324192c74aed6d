// sim/epos/epos4_drive.hpp: one emulated maxon EPOS4 (CANopen CiA 301 slave, CiA 402 servo
// drive) with its object dictionary, SDO server, NMT slave, heartbeat producer/consumer, EMCY
// producer, PDOs, power state machine and the control cascade of its modes: profile position (1),
// profile velocity (3), homing (6, homing_mode.hpp), CSP (8), CSV (9), CST (10).
//
// API (virtual time, single-threaded, deterministic: the same calls give the same frames):
//
//   epos::FrameQueue out;                        // or epos::BusSink out(bus);
//   epos::Epos4Drive drive(node_id, out);        // transmits through `out`, never owns a bus
//   drive.power_on(t0);                          // transition 0, boot-up frame, NMT
//   pre-operational for each received frame f at time t:
//     drive.on_frame(f, t);                      // NMT, SYNC, SDO, RPDO, heartbeats of others
//   every step (10 kHz in epos-sim; the plant's step in lockstep):
//     MotorCommand cmd = drive.step(now, dt, motor.feedback());   // feedback measured at `now`
//     motor.advance(cmd, dt);                                      // cmd holds for [now, now+dt)
//
// Frames are emitted from inside on_frame() (SDO answers, TPDOs at SYNC, EMCY) and step()
// (heartbeats, event-driven TPDOs, EMCY of faults, SDO timeouts), stamped with the call's time.
// TPDOs sent at a SYNC carry the values the drive held at that instant (the newest feedback it was
// given by step() or sense(): the encoder is latched at SYNC); synchronous RPDO data is applied at
// the next SYNC, after that SYNC's TPDOs were encoded.
//
// Time between two steps that no step covered (now > the previous now + dt: the process running
// the drive stalled) is a stall: its loop cycles are dropped (motion_cascade.hpp), the stall is
// counted (stalls()), and the motor, which the caller did not advance either, resumes from where
// it was. A real drive never stalls; this keeps the emulator's delay from becoming motion.
//
// Fault injection (inject()) drives the same supervision paths as real causes do; each fault
// sends its EPOS4 EMCY code and runs the fault reaction 605E (heartbeat loss: the 6007 reaction).
#pragma once

#include <array>
#include <cstdint>

#include "firmware/canopen/cia301.hpp"
#include "firmware/canopen/cia402.hpp"
#include "firmware/canopen/epos4_objects.hpp"
#include "hal/can.hpp"
#include "sim/epos/brake_output.hpp"
#include "sim/epos/drive_wiring.hpp"
#include "sim/epos/error_manager.hpp"
#include "sim/epos/frame_sink.hpp"
#include "sim/epos/heartbeat.hpp"
#include "sim/epos/homing_mode.hpp"
#include "sim/epos/motion_cascade.hpp"
#include "sim/epos/motor_seam.hpp"
#include "sim/epos/object_dictionary.hpp"
#include "sim/epos/parameter_store.hpp"
#include "sim/epos/pdo_engine.hpp"
#include "sim/epos/power_state_machine.hpp"
#include "sim/epos/profile_position_setpoints.hpp"
#include "sim/epos/sdo_server.hpp"

namespace hip::sim::epos {

// Supply supervision thresholds of the EPOS4 50/5 (nominal supply 10..50 V). unverified: the
// firmware specification gives the errors, not the trip levels; these bracket the rated range.
inline constexpr double kUndervoltageTrip_V = 8.0;
inline constexpr double kOvervoltageTrip_V = 56.0;
// Overcurrent trips when the measured current exceeds this multiple of 3001:02 (unverified: the
// hardware comparator level is not documented in our sources).
inline constexpr double kOvercurrentTripFactor = 1.5;

enum class Fault : std::uint8_t {
  kOvercurrent,     // EMCY 0x2310
  kUndervoltage,    // EMCY 0x3220
  kOvervoltage,     // EMCY 0x3210
  kFollowingError,  // EMCY 0x8611 (CSP, |60F4| > 6065)
  kEncoderLoss,     // EMCY 0x7320 (encoder signals lost)
  kHeartbeatLoss,   // EMCY 0x8130: incoming heartbeats are dropped, the consumer (1016) times out
  kParameterError,  // EMCY 0x6320: enabled with a motor type / sensors the fitted motor lacks
};
inline constexpr int kFaultCount = 7;
std::uint16_t emcy_code_of(Fault f) noexcept;

struct DriveConfig {
  CascadeGains gains{};
  hal::Nanos init_time = 0;  // time spent in "not ready to switch on" after power-on
  double undervoltage_V = kUndervoltageTrip_V;
  double overvoltage_V = kOvervoltageTrip_V;
  DriveWiring wiring{};                // the motor and encoder as fitted (drive_wiring.hpp)
  hal::Nanos brake_release_delay = 0;  // brake output released this long after Operation enabled
};

class Epos4Drive final : private SdoWriteHook {
 public:
  using State = canopen::cia402::State;

  Epos4Drive(canopen::NodeId node, FrameSink& out, DriveConfig config = {});
  // Its parts refer to each other (the SDO server to the dictionary and the drive): not copyable.
  Epos4Drive(const Epos4Drive&) = delete;
  Epos4Drive& operator=(const Epos4Drive&) = delete;

  void power_on(hal::Nanos now);
  void on_frame(const hal::CanFrame& frame, hal::Nanos now);
  MotorCommand step(hal::Nanos now, hal::Nanos dt, const MotorFeedback& feedback);
  // The sensors at this instant, without running the loops: the runners call it just before
  // on_frame(SYNC) with the plant brought to the SYNC's time, so that the TPDOs carry the encoder
  // as it is at the SYNC (the real drive's encoder counts continuously) rather than as it was at
  // the last step, up to one step earlier. step() does the same first.
  void sense(const MotorFeedback& feedback);

  // Fault injection: active = true holds the cause until called again with false (it is a
  // condition of the hardware around the drive, so NMT resets do not clear it).
  void inject(Fault f, bool active = true) noexcept {
    injected_[static_cast<std::size_t>(f)] = active;
  }
  // The wiring can be changed between power cycles (a technician rewires the rig).
  void set_wiring(const DriveWiring& w) noexcept { config_.wiring = w; }
  // Non-volatile memory shared with other drives and a file (epos-sim --store); without one the
  // drive keeps its own in memory. Must outlive the drive; takes effect at the next boot.
  void use_store(ParameterStore& store) noexcept { store_ = &store; }

  // Observation (tests, the runner, telemetry).
  canopen::NodeId node() const noexcept { return node_; }
  State state() const noexcept { return psm_.state(); }
  int last_transition() const noexcept { return psm_.last_transition(); }
  canopen::NmtState nmt_state() const noexcept { return nmt_; }
  std::uint16_t statusword() const noexcept;
  std::uint8_t error_register() const noexcept { return errors_.error_register(); }
  const MotorCommand& last_command() const noexcept { return command_; }
  // The holding-brake output (brake_output.hpp): engaged unless in Operation enabled.
  bool brake_engaged() const noexcept { return brake_.engaged(); }
  // The resolution 3010:01 configures (the motor models count at it; DriveWiring rescales).
  std::int32_t encoder_counts_per_turn() const noexcept;
  std::int64_t position_counts() const noexcept { return position_; }
  const ObjectDictionary& od() const noexcept { return od_; }
  ObjectDictionary& od() noexcept { return od_; }
  const SdoServer& sdo() const noexcept { return sdo_; }
  const PdoEngine& pdo() const noexcept { return pdo_; }
  std::uint64_t syncs() const noexcept { return syncs_; }
  // Stalls: gaps between steps (see above), their number, summed and longest length.
  std::uint64_t stalls() const noexcept { return stalls_; }
  hal::Nanos stalled_time() const noexcept { return stalled_time_; }
  hal::Nanos longest_stall() const noexcept { return longest_stall_; }
  std::uint64_t dropped_loop_cycles() const noexcept { return cascade_.dropped_ticks(); }
  const HomingMode& homing() const noexcept { return homing_; }

 private:
  canopen::SdoAbort validate_write(const Entry& e, std::int64_t value) override;
  void after_write(const Entry& e, std::int64_t value) override;

  void emit(std::uint32_t id, std::span<const std::uint8_t> data);
  void send_emcy(const ErrorManager::Payload& p);
  void boot(bool reset_application);
  void on_nmt(const hal::CanFrame& f);
  void on_sync(const hal::CanFrame& f);
  void on_heartbeat_lost();
  void raise_fault(Fault f);
  void raise_communication_error(canopen::EmcyCode code);
  void supervise(const MotorFeedback& fb);
  void process_inputs(bool at_sync);
  void refresh_actual_values();
  canopen::SdoAbort store_command(const Entry& e, std::int64_t value);
  void apply_stored();
  bool fitted_motor_mismatch() const noexcept;
  double axis_sign() const noexcept;
  void restart_motion();
  void update_target_reached();
  OptionCodes options() const noexcept;
  bool fault_cause_active() const noexcept;
  canopen::cia402::Mode mode() const noexcept;
  double counts_per_rad() const noexcept;
  CascadeInputs cascade_inputs() const noexcept;
  HomingSettings homing_settings() const noexcept;
  HomingSensors homing_sensors() const noexcept;
  void update_homing();

  canopen::NodeId node_;
  FrameSink& out_;
  DriveConfig config_;
  ObjectDictionary od_;
  SdoServer sdo_;
  PdoEngine pdo_;
  ErrorManager errors_;
  PowerStateMachine psm_;
  MotionCascade cascade_;
  HeartbeatProducer hb_producer_;
  HeartbeatConsumer hb_consumer_;
  BrakeOutput brake_;

  canopen::NmtState nmt_ = canopen::NmtState::kBootUp;
  hal::Nanos now_ = 0;
  hal::Nanos power_on_time_ = 0;
  std::array<bool, kFaultCount> injected_{};
  std::array<bool, kFaultCount> cause_{};    // the condition is present now
  std::array<bool, kFaultCount> latched_{};  // raised and not yet reset
  bool communication_warning_ = false;
  bool previous_reset_bit_ = false;
  std::uint64_t controlwords_seen_ = 0;  // RPDOs with 6040 processed (pdo_engine.hpp)
  bool controlword_written_ = false;     // an SDO write of 6040 not yet processed
  bool powered_ = false;
  bool have_feedback_ = false;
  MotorFeedback feedback_{};  // as the drive senses it (wiring and axis polarity applied)
  std::int32_t last_encoder_ = 0;
  double sensed_exact_ = 0.0;       // what the fitted encoder shows, unwrapped, unrounded
  std::int64_t sensed_counts_ = 0;  // the same, in whole counts
  ParameterStore own_store_{};
  ParameterStore* store_ = &own_store_;
  std::int64_t position_ = 0;
  CascadeOutputs cascade_out_{};
  MotorCommand command_{};
  std::uint64_t syncs_ = 0;
  bool target_applied_ = false;
  std::int32_t applied_target_ = 0;
  ProfilePositionSetPoints setpoints_;
  bool was_following_ = false;
  bool target_reached_ = false;  // statusword bit 10 in PP and PV
  HomingMode homing_;
  bool previous_homing_bit_ = false;  // controlword bit 4 in homing mode (start on its rise)
  std::uint32_t index_pulses_ = 0;  // the encoder's index pulses seen, and the counter at the last
  std::int64_t index_position_ = 0;
  hal::Nanos in_window_since_ = -1;  // 6067/6068 (PP), 606D/606E (PV)
  hal::Nanos step_end_ = -1;         // now + dt of the last step
  std::uint64_t stalls_ = 0;
  hal::Nanos stalled_time_ = 0;
  hal::Nanos longest_stall_ = 0;
};

}  // namespace hip::sim::epos
