// sim/epos/epos4_drive.cpp: the emulated EPOS4: frame dispatch (CiA 301 predefined connection
// set), NMT slave (CiA 301 7.3.2), device write rules, supervision and fault reactions (CiA 402
// 6.2, 605E, 6007), the link between the power state machine and the motion cascade, and the
// statusword bits of the modes (CiA 402-2: PP 12.2 target reached / set-point acknowledge,
// PV 10.2 target reached, homing 9.2 attained / error, CSP/CSV/CST "drive follows the command
// value").
#include "sim/epos/epos4_drive.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace hip::sim::epos {

using canopen::EmcyCode;
using canopen::NmtState;
using canopen::SdoAbort;
using canopen::cia402::Mode;
namespace cob = canopen::cob;
namespace od = canopen::od;
namespace sw = canopen::cia402::sw;

namespace {
constexpr double kTwoPi = 6.283185307179586;
constexpr double kRpmToRadS = kTwoPi / 60.0;
constexpr std::size_t idx(Fault f) { return static_cast<std::size_t>(f); }
}  // namespace

std::uint16_t emcy_code_of(Fault f) noexcept {
  switch (f) {
    case Fault::kOvercurrent:
      return static_cast<std::uint16_t>(EmcyCode::kOvercurrent);
    case Fault::kUndervoltage:
      return static_cast<std::uint16_t>(EmcyCode::kUndervoltage);
    case Fault::kOvervoltage:
      return static_cast<std::uint16_t>(EmcyCode::kOvervoltage);
    case Fault::kFollowingError:
      return static_cast<std::uint16_t>(EmcyCode::kFollowingError);
    case Fault::kEncoderLoss:
      return static_cast<std::uint16_t>(EmcyCode::kEncoderError);
    case Fault::kHeartbeatLoss:
      return static_cast<std::uint16_t>(EmcyCode::kHeartbeatError);
    case Fault::kParameterError:
      return static_cast<std::uint16_t>(EmcyCode::kParameterError);
  }
  return static_cast<std::uint16_t>(EmcyCode::kGeneric);
}

Epos4Drive::Epos4Drive(canopen::NodeId node, FrameSink& out, DriveConfig config)
    : node_(node),
      out_(out),
      config_(config),
      od_(node),
      sdo_(od_, *this),
      pdo_(od_),
      errors_(od_),
      cascade_(config.gains),
      brake_(config.brake_release_delay) {
  od_.set(od::kNodeId, node);
}

// ---------------------------------------------------------------- frames and NMT

void Epos4Drive::emit(std::uint32_t id, std::span<const std::uint8_t> data) {
  hal::CanFrame f;
  f.id = id;
  f.len = static_cast<std::uint8_t>(data.size());
  for (std::size_t i = 0; i < data.size() && i < 8; ++i) f.data[i] = data[i];
  f.timestamp = now_;
  out_.emit(f);
}

void Epos4Drive::send_emcy(const ErrorManager::Payload& p) {
  if (nmt_ == NmtState::kPreOperational || nmt_ == NmtState::kOperational) {
    emit(static_cast<std::uint32_t>(od_.get(od::kCobIdEmcy)), p);
  }
}

void Epos4Drive::power_on(hal::Nanos now) {
  now_ = now;
  powered_ = true;
  boot(true);
}

void Epos4Drive::boot(bool reset_application) {
  if (reset_application) {
    od_.reset_all();
    od_.set(od::kNodeId, node_);
    apply_stored();
    psm_.power_on();
    power_on_time_ = now_;
    step_end_ = -1;
    cause_ = {};
    latched_ = {};
    communication_warning_ = false;
    previous_reset_bit_ = false;
  } else {
    od_.reset_communication();
    apply_stored();  // the communication objects among them; the others are unchanged anyway
  }
  sdo_.reset();
  pdo_.rebuild();
  hb_consumer_.reset();
  for (int i = 0; i < HeartbeatConsumer::kSlots; ++i) {
    hb_consumer_.configure(i, static_cast<std::uint32_t>(od_.get(
                                  {od::kConsumerHeartbeat, static_cast<std::uint8_t>(i + 1)})));
  }
  hb_producer_.configure(static_cast<std::uint16_t>(od_.get(od::kProducerHeartbeat)), now_);
  nmt_ = NmtState::kBootUp;
  const std::uint8_t bootup = 0x00;
  emit(cob::kHeartbeat + node_, std::span<const std::uint8_t>(&bootup, 1));
  nmt_ = NmtState::kPreOperational;
  refresh_actual_values();
}

void Epos4Drive::on_nmt(const hal::CanFrame& f) {
  if (f.len != 2 || f.rtr) return;  // CiA 301: NMT frames are exactly [cs, node]
  if (f.data[1] != 0 && f.data[1] != node_) return;
  switch (static_cast<canopen::NmtCommand>(f.data[0])) {
    case canopen::NmtCommand::kStart:
      if (nmt_ != NmtState::kOperational) pdo_.start();
      nmt_ = NmtState::kOperational;
      break;
    case canopen::NmtCommand::kStop:
      sdo_.reset();
      nmt_ = NmtState::kStopped;
      break;
    case canopen::NmtCommand::kEnterPreOperational:
      nmt_ = NmtState::kPreOperational;
      break;
    case canopen::NmtCommand::kResetNode:
      boot(true);
      break;
    case canopen::NmtCommand::kResetCommunication:
      boot(false);
      break;
    default:
      break;  // unknown command specifier: ignored
  }
  refresh_actual_values();
}

void Epos4Drive::on_frame(const hal::CanFrame& f, hal::Nanos now) {
  now_ = now;
  if (!powered_ || f.extended || !f.valid()) return;
  if (f.id == cob::kNmt) {
    on_nmt(f);
    return;
  }
  if (nmt_ == NmtState::kBootUp) return;
  const std::span<const std::uint8_t> data(f.data.data(), f.len);
  if (f.id == (static_cast<std::uint32_t>(od_.get(od::kCobIdSync)) & hal::kStdIdMask)) {
    if (nmt_ != NmtState::kStopped && !f.rtr) on_sync(f);
    return;
  }
  if (f.id == cob::kSdoRx + node_) {
    if (nmt_ == NmtState::kStopped || f.rtr) return;
    if (const auto reply = sdo_.on_request(data, now)) emit(cob::kSdoTx + node_, *reply);
    refresh_actual_values();
    return;
  }
  if (f.id > cob::kHeartbeat && f.id <= cob::kHeartbeat + canopen::kMaxNodeId) {
    if (f.id != cob::kHeartbeat + node_ && f.len >= 1 && !f.rtr &&
        !injected_[idx(Fault::kHeartbeatLoss)]) {
      hb_consumer_.on_heartbeat(static_cast<std::uint8_t>(f.id - cob::kHeartbeat), now);
    }
    return;
  }
  if (nmt_ != NmtState::kOperational) return;  // PDOs only in NMT operational
  switch (pdo_.on_frame(f)) {
    case PdoEngine::RxResult::kTooShort:
      raise_communication_error(EmcyCode::kPdoLengthError);
      break;
    case PdoEngine::RxResult::kTooLong:
      raise_communication_error(EmcyCode::kPdoLengthExceeded);
      process_inputs(false);
      break;
    case PdoEngine::RxResult::kApplied:
      process_inputs(false);
      break;
    case PdoEngine::RxResult::kBuffered:
    case PdoEngine::RxResult::kNotPdo:
      break;
  }
}

void Epos4Drive::on_sync(const hal::CanFrame& f) {
  if (f.len != 0) {  // no SYNC counter (1019 absent): a SYNC must be empty
    raise_communication_error(EmcyCode::kUnexpectedSyncLength);
    return;
  }
  ++syncs_;
  if (nmt_ != NmtState::kOperational) return;
  refresh_actual_values();
  pdo_.on_sync(now_, out_);
  pdo_.apply_synchronous_rpdos();
  process_inputs(true);
}

// ---------------------------------------------------------------- SDO write rules

// Parameters saved by 1010 "save": every writable object except commands and set-points (and
// 1010/1011 themselves), which a real drive does not keep across a power cycle either.
namespace {
bool is_stored_parameter(const Entry& e) {
  if (e.access != Access::kRw) return false;
  switch (e.index) {
    case 0x1010:
    case 0x1011:
    case 0x6040:
    case 0x6071:
    case 0x607A:
    case 0x60FF:
    case 0x60B1:
    case 0x60B2:
      return false;
    default:
      return !(e.index == od::kErrorHistory && e.sub == 0);
  }
}
}  // namespace

void Epos4Drive::apply_stored() {
  for (const StoredValue& v : store_->values(node_)) {
    const int r = od_.row(v.object);
    if (r >= 0 && is_stored_parameter(od_.entry(r))) od_.set_row(r, v.value);
  }
}

// 1010:01 "save" writes every stored parameter to the non-volatile memory; 1011:01 "load" clears
// it, so the next power-on or NMT reset restores the factory defaults (CiA 301 7.5.2.13-14). Any
// other value, or a memory that cannot be written, is refused with "cannot be stored".
SdoAbort Epos4Drive::store_command(const Entry& e, std::int64_t value) {
  if (e.index == 0x1010) {
    if (value != canopen::kSaveSignature) return SdoAbort::kCannotStore;
    std::vector<StoredValue> values;
    for (int r = 0; r < static_cast<int>(od_.entries().size()); ++r) {
      if (is_stored_parameter(od_.entry(r)))
        values.push_back({od_.entry(r).address(), od_.get_row(r)});
    }
    return store_->save(node_, std::move(values)) ? SdoAbort::kNone : SdoAbort::kCannotStore;
  }
  if (value != canopen::kLoadSignature) return SdoAbort::kCannotStore;
  return store_->clear(node_) ? SdoAbort::kNone : SdoAbort::kCannotStore;
}

SdoAbort Epos4Drive::validate_write(const Entry& e, std::int64_t value) {
  if ((e.address() == od::kStoreParameters || e.address() == od::kRestoreDefaults)) {
    return store_command(e, value);
  }
  if (PdoEngine::is_pdo_object(e.index)) {
    if (PdoEngine::is_mapping_object(e.index) && nmt_ != NmtState::kPreOperational) {
      return SdoAbort::kDeviceState;
    }
    return pdo_.validate_write(e, value);
  }
  if (e.index == od::kConsumerHeartbeat && e.sub >= 1) {
    const auto node = (value >> 16) & 0xFF;
    for (std::uint8_t s = 1; s <= HeartbeatConsumer::kSlots; ++s) {
      const std::int64_t other = od_.get({od::kConsumerHeartbeat, s});
      if (s != e.sub && node != 0 && (value & 0xFFFF) != 0 && ((other >> 16) & 0xFF) == node &&
          (other & 0xFFFF) != 0) {
        return SdoAbort::kParameterIncompatible;  // CiA 301: one entry per monitored node
      }
    }
  }
  const bool motor_data = e.index == od::kMotorData || e.index == 0x3002 || e.index == 0x3003 ||
                          e.index == 0x3010 || e.index == od::kMotorType.index ||
                          e.index == 0x3000 || e.index == 0x30A0;
  if (motor_data && psm_.power_stage_enabled()) return SdoAbort::kDeviceState;
  return SdoAbort::kNone;
}

void Epos4Drive::after_write(const Entry& e, std::int64_t value) {
  if (e.address() == od::kStoreParameters || e.address() == od::kRestoreDefaults) {
    od_.set(e.address(), 1);  // reads give the capability, not the signature
  } else if (PdoEngine::is_pdo_object(e.index)) {
    pdo_.rebuild();
  } else if (e.index == od::kErrorHistory && e.sub == 0) {
    errors_.clear_history();
  } else if (e.index == od::kConsumerHeartbeat && e.sub >= 1) {
    hb_consumer_.configure(e.sub - 1, static_cast<std::uint32_t>(value));
  } else if (e.address() == od::kProducerHeartbeat) {
    hb_producer_.configure(static_cast<std::uint16_t>(value), now_);
  } else if (e.address() == od::kNominalCurrent || e.address() == od::kTorqueConstant) {
    // 6076 motor rated torque [uNm] = nominal current [mA] x torque constant [uNm/A] / 1000.
    od_.set(od::kMotorRatedTorque,
            od_.get(od::kNominalCurrent) * od_.get(od::kTorqueConstant) / 1000);
  }
  if (e.address() == od::kControlword) controlword_written_ = true;
  if (e.address() == od::kControlword || e.address() == od::kTargetPosition ||
      e.address() == od::kModesOfOperation || e.address() == od::kTargetVelocity) {
    process_inputs(false);
  }
}

// ---------------------------------------------------------------- supervision and reactions

OptionCodes Epos4Drive::options() const noexcept {
  return {static_cast<std::int16_t>(od_.get(od::kQuickStopOption)),
          static_cast<std::int16_t>(od_.get(od::kShutdownOption)),
          static_cast<std::int16_t>(od_.get(od::kDisableOperationOption)),
          static_cast<std::int16_t>(od_.get(od::kFaultReactionOption))};
}

bool Epos4Drive::fault_cause_active() const noexcept {
  for (bool c : cause_) {
    if (c) return true;
  }
  return false;
}

void Epos4Drive::raise_fault(Fault f) {
  if (latched_[idx(f)]) return;
  latched_[idx(f)] = true;
  send_emcy(errors_.raise(emcy_code_of(f), true));
  psm_.on_fault(options());
}

void Epos4Drive::raise_communication_error(EmcyCode code) {
  communication_warning_ = true;
  send_emcy(errors_.raise(static_cast<std::uint16_t>(code), false));
}

void Epos4Drive::on_heartbeat_lost() {
  switch (od_.get(od::kAbortConnectionOption)) {
    case 1:  // fault signal: fault reaction 605E
      raise_fault(Fault::kHeartbeatLoss);
      return;
    case 2:
      raise_communication_error(EmcyCode::kHeartbeatError);
      psm_.on_abort_connection_disable_voltage();
      break;
    case 3:
      raise_communication_error(EmcyCode::kHeartbeatError);
      psm_.on_abort_connection_quick_stop(options());
      break;
    default:
      raise_communication_error(EmcyCode::kHeartbeatError);
      break;
  }
}

void Epos4Drive::supervise(const MotorFeedback& fb) {
  const double limit_A = static_cast<double>(od_.get(od::kOutputCurrentLimit)) * 1e-3;
  cause_[idx(Fault::kOvercurrent)] = injected_[idx(Fault::kOvercurrent)] ||
                                     std::abs(fb.current_A) > kOvercurrentTripFactor * limit_A;
  cause_[idx(Fault::kUndervoltage)] =
      injected_[idx(Fault::kUndervoltage)] || fb.supply_voltage_V < config_.undervoltage_V;
  cause_[idx(Fault::kOvervoltage)] =
      injected_[idx(Fault::kOvervoltage)] || fb.supply_voltage_V > config_.overvoltage_V;
  cause_[idx(Fault::kEncoderLoss)] = injected_[idx(Fault::kEncoderLoss)] || !fb.encoder_ok;
  const auto window = static_cast<std::uint32_t>(od_.get(od::kFollowingErrorWindow));
  const bool position_following =
      (mode() == Mode::kCyclicSyncPosition || mode() == Mode::kProfilePosition) && psm_.following();
  cause_[idx(Fault::kFollowingError)] =
      injected_[idx(Fault::kFollowingError)] ||
      (position_following && window != 0xFFFFFFFFu &&
       std::llabs(cascade_.following_error_counts()) > static_cast<long long>(window));
  cause_[idx(Fault::kHeartbeatLoss)] = false;  // a loss is an event, not a lasting condition
  cause_[idx(Fault::kParameterError)] = injected_[idx(Fault::kParameterError)] ||
                                        (psm_.power_stage_enabled() && fitted_motor_mismatch());
  for (int i = 0; i < kFaultCount; ++i) {
    if (cause_[static_cast<std::size_t>(i)]) raise_fault(static_cast<Fault>(i));
  }
}

void Epos4Drive::process_inputs(bool at_sync) {
  // 6060 may arrive by SDO or RPDO; the drive switches when it holds a mode it runs (an RPDO
  // bypasses the SDO range check: other values are not taken).
  const std::int64_t requested = od_.get(od::kModesOfOperation);
  if (requested != od_.get(od::kModesOfOperationDisplay) &&
      ObjectDictionary::check_range(od_.entry(od_.row(od::kModesOfOperation)), requested) ==
          SdoAbort::kNone) {
    od_.set(od::kModesOfOperationDisplay, requested);
    restart_motion();
  }
  if (pdo_.controlwords_received() != controlwords_seen_ || controlword_written_) {
    controlwords_seen_ = pdo_.controlwords_received();
    controlword_written_ = false;
    psm_.controlword_received();
  }
  const auto cw = static_cast<std::uint16_t>(od_.get(od::kControlword));
  const bool reset_bit = cw & canopen::cia402::cw::kFaultReset;
  const bool reset_edge = reset_bit && !previous_reset_bit_;
  previous_reset_bit_ = reset_bit;
  const State before = psm_.state();
  psm_.on_controlword(cw, options(), fault_cause_active());
  if (reset_edge && !fault_cause_active()) {
    // Fault reset (transition 15, or in any state for warnings): errors acknowledged.
    latched_ = {};
    communication_warning_ = false;
    if (const auto p = errors_.reset()) send_emcy(*p);
  }
  if ((before != State::kOperationEnabled && psm_.state() == State::kOperationEnabled) ||
      (psm_.following() && !was_following_)) {
    restart_motion();
  }
  was_following_ = psm_.following();
  if (mode() == Mode::kHoming) {
    const bool start_bit = cw & canopen::cia402::cw::kHomingStart;
    if (!psm_.following() || !start_bit) {
      homing_.interrupt(position_);
    } else if (!previous_homing_bit_) {
      homing_.start(homing_settings(), homing_sensors());
    }
    previous_homing_bit_ = start_bit && psm_.following();
  }
  const auto target = static_cast<std::int32_t>(od_.get(od::kTargetPosition));
  if (mode() == Mode::kProfilePosition && psm_.following()) {
    const auto active = static_cast<double>(setpoints_.active_target());
    setpoints_.update(cw, target, position_, cascade_.profile().at_rest_on(active));
  }
  update_target_reached();  // a new set-point, 60FF or halt shows in this statusword already
  // CSP takes 607A at every SYNC (synchronous RPDO) and whenever it is written otherwise.
  if (mode() == Mode::kCyclicSyncPosition && psm_.following() &&
      (at_sync || !target_applied_ || target != applied_target_)) {
    target_applied_ = true;
    applied_target_ = target;
    const std::int64_t unwrapped =
        position_ + static_cast<std::int32_t>(static_cast<std::uint32_t>(target) -
                                              static_cast<std::uint32_t>(position_));
    const std::int64_t value = od_.get(od::kInterpolationPeriodValue);
    const std::int64_t exponent = od_.get(od::kInterpolationPeriodIndex);
    hal::Nanos period = value * 1'000'000'000;
    for (std::int64_t i = 0; i > exponent; --i) period /= 10;
    cascade_.set_position_target(unwrapped, now_, period);
  }
  refresh_actual_values();
}

// Enable, mode switch, end of a stop: the loops and the profile start from the shaft's state and
// PP has no set-point yet (the master gives one with bit 4).
void Epos4Drive::restart_motion() {
  cascade_.reset(position_, now_);
  setpoints_.reset(position_);
  homing_.reset(position_);
  previous_homing_bit_ = false;
  target_applied_ = false;
  target_reached_ = false;
  in_window_since_ = -1;
}

// ---------------------------------------------------------------- the cycle

Mode Epos4Drive::mode() const noexcept {
  return static_cast<Mode>(static_cast<std::int8_t>(od_.get(od::kModesOfOperationDisplay)));
}

std::int32_t Epos4Drive::encoder_counts_per_turn() const noexcept {
  return static_cast<std::int32_t>(4 * od_.get(od::kEncoderPulses));
}

// A brushed motor cannot be commutated as a brushless one, nor with Hall sensors it lacks.
bool Epos4Drive::fitted_motor_mismatch() const noexcept {
  const std::uint16_t fitted = config_.wiring.motor_type;
  if (fitted == 0) return false;
  if (od_.get(od::kMotorType) != fitted) return true;
  const auto sensors = static_cast<std::uint32_t>(od_.get(od::kSensorsConfiguration));
  return fitted == canopen::kMotorTypeBrushedDc && ((sensors >> 16) & 0xFF) != 0;
}

// 3000:04 bit 0 turns the axis's positive direction around: commanded current and sensed motion
// change sign together.
double Epos4Drive::axis_sign() const noexcept {
  return (od_.get(od::kAxisConfigurationMisc) & canopen::kAxisPolarityInverted) ? -1.0 : 1.0;
}

double Epos4Drive::counts_per_rad() const noexcept {
  return static_cast<double>(encoder_counts_per_turn()) / kTwoPi;
}

CascadeInputs Epos4Drive::cascade_inputs() const noexcept {
  CascadeInputs in;
  in.mode = mode();
  in.power = psm_.power_stage_enabled();
  in.stop = psm_.stop();
  // CST: per mille of 6076 [uNm] -> N m -> A through 3001:05 [uNm/A]. Without a torque constant
  // the per mille is taken of the nominal current (6076 = 3001:01 x 3001:05 makes that the same).
  const double per_mille =
      static_cast<double>(od_.get(od::kTargetTorque) + od_.get(od::kTorqueOffset));
  const auto kt = static_cast<double>(od_.get(od::kTorqueConstant));
  in.target_current_A =
      kt > 0.0 ? per_mille * 1e-3 * static_cast<double>(od_.get(od::kMotorRatedTorque)) / kt
               : per_mille * 1e-3 * static_cast<double>(od_.get(od::kNominalCurrent)) * 1e-3;
  in.target_current_A *= config_.wiring.rated_torque_factor;
  in.target_velocity_rad_s =
      static_cast<double>(od_.get(od::kTargetVelocity) + od_.get(od::kVelocityOffset)) * kRpmToRadS;
  in.current_limit_A = static_cast<double>(od_.get(od::kOutputCurrentLimit)) * 1e-3;
  in.max_speed_rad_s = static_cast<double>(od_.get(od::kMaxMotorSpeed)) * kRpmToRadS;
  in.slow_down_decel = static_cast<double>(od_.get(od::kProfileDeceleration)) * kRpmToRadS;
  in.quick_stop_decel = static_cast<double>(od_.get(od::kQuickStopDeceleration)) * kRpmToRadS;
  // PP / PV: rpm and rpm/s -> counts/s and counts/s^2. 607F bounds both modes, 6081 sets PP's.
  const double rpm_to_counts_s = static_cast<double>(encoder_counts_per_turn()) / 60.0;
  const auto max_profile = static_cast<double>(od_.get(od::kMaxProfileVelocity));
  const double profile_rpm =
      in.mode == Mode::kProfilePosition
          ? std::min(static_cast<double>(od_.get(od::kProfileVelocity)), max_profile)
          : max_profile;
  in.profile_limits.velocity = profile_rpm * rpm_to_counts_s;
  in.profile_limits.acceleration =
      static_cast<double>(od_.get(od::kProfileAcceleration)) * rpm_to_counts_s;
  in.profile_limits.deceleration =
      static_cast<double>(od_.get(od::kProfileDeceleration)) * rpm_to_counts_s;
  in.profile_target_counts = static_cast<double>(setpoints_.active_target());
  in.profile_target_velocity_counts =
      static_cast<double>(od_.get(od::kTargetVelocity)) * rpm_to_counts_s;
  in.halt = od_.get(od::kControlword) & canopen::cia402::cw::kHalt;
  if (in.mode == Mode::kHoming) {
    // The searches run as PV, the offset move and the hold as PP, all ramped at 609A.
    const HomingDemand d = homing_.demand();
    const HomingSettings h = homing_settings();
    in.mode = d.velocity ? Mode::kProfileVelocity : Mode::kProfilePosition;
    in.profile_limits.velocity =
        std::min(std::max(h.switch_speed, h.zero_speed), max_profile * rpm_to_counts_s);
    in.profile_limits.acceleration = in.profile_limits.deceleration =
        static_cast<double>(od_.get(od::kHomingAcceleration)) * rpm_to_counts_s;
    in.profile_target_counts = static_cast<double>(d.target);
    in.profile_target_velocity_counts = d.speed;
    in.halt = false;
  }
  return in;
}

HomingSettings Epos4Drive::homing_settings() const noexcept {
  const double rpm_to_counts_s = static_cast<double>(encoder_counts_per_turn()) / 60.0;
  HomingSettings h;
  h.method = static_cast<int>(od_.get(od::kHomingMethod));
  h.switch_speed = static_cast<double>(od_.get(od::kHomingSwitchSpeed)) * rpm_to_counts_s;
  h.zero_speed = static_cast<double>(od_.get(od::kHomingZeroSpeed)) * rpm_to_counts_s;
  h.current_threshold_A = static_cast<double>(od_.get(od::kHomingCurrentThreshold)) * 1e-3;
  h.home_offset = od_.get(od::kHomeOffset);
  h.home_position = od_.get(od::kHomePosition);
  h.counts_per_turn = encoder_counts_per_turn();
  return h;
}

HomingSensors Epos4Drive::homing_sensors() const noexcept {
  return HomingSensors{position_, feedback_.current_A, index_pulses_, index_position_};
}

// One step of a running homing; on the reference the counter shifts (homing_mode.hpp) and the
// loops restart from the shifted count, resting where the shaft is.
void Epos4Drive::update_homing() {
  if (mode() != Mode::kHoming || !psm_.following()) return;
  const HomingDemand d = homing_.demand();
  const bool at_rest = !d.velocity && cascade_.profile().at_rest_on(static_cast<double>(d.target));
  if (const auto shift = homing_.update(homing_sensors(), at_rest)) {
    position_ += *shift;
    index_position_ += *shift;
    const HomingMode kept = homing_;
    restart_motion();
    homing_ = kept;
    previous_homing_bit_ = true;
  }
}

std::uint16_t Epos4Drive::statusword() const noexcept {
  std::uint16_t s = psm_.statusword_state_bits();
  if (communication_warning_) s |= sw::kWarning;
  if (nmt_ == NmtState::kOperational) s |= sw::kRemote;
  if (psm_.state() == State::kQuickStopActive && psm_.stop() == StopKind::kHold)
    s |= sw::kTargetReached;
  if (psm_.power_stage_enabled() && (cascade_out_.current_limited || cascade_out_.speed_limited)) {
    s |= sw::kInternalLimit;
  }
  const Mode m = mode();
  const bool cyclic = m == Mode::kCyclicSyncPosition || m == Mode::kCyclicSyncVelocity ||
                      m == Mode::kCyclicSyncTorque;
  if (cyclic && psm_.following()) s |= sw::kFollowsCommand;
  const bool profile = m == Mode::kProfilePosition || m == Mode::kProfileVelocity;
  if (profile && psm_.following() && target_reached_) s |= sw::kTargetReached;
  if (m == Mode::kHoming && psm_.following()) s |= homing_.homing_bits();
  if (m == Mode::kProfilePosition && psm_.following() && setpoints_.acknowledge()) {
    s |= sw::kSetPointAcknowledge;
  }
  if ((m == Mode::kCyclicSyncPosition || m == Mode::kProfilePosition) &&
      psm_.power_stage_enabled()) {
    const auto window = static_cast<std::uint32_t>(od_.get(od::kFollowingErrorWindow));
    if (window != 0xFFFFFFFFu &&
        std::llabs(cascade_.following_error_counts()) > static_cast<long long>(window)) {
      s |= sw::kFollowingError;
    }
  }
  return s;
}

void Epos4Drive::refresh_actual_values() {
  od_.set(od::kStatusword, statusword());
  // The counter as the drive keeps it: the encoder's, shifted by homing (homing_mode.hpp).
  od_.set(
      od::kPositionActual,
      static_cast<std::int32_t>(static_cast<std::uint32_t>(static_cast<std::uint64_t>(position_))));
  od_.set(od::kVelocityActual, std::llround(feedback_.velocity_rad_s / kRpmToRadS));
  const auto rated = static_cast<double>(od_.get(od::kMotorRatedTorque));
  const auto kt = static_cast<double>(od_.get(od::kTorqueConstant));
  const double nominal_A = static_cast<double>(od_.get(od::kNominalCurrent)) * 1e-3;
  double per_mille = 0.0;
  if (rated > 0.0 && kt > 0.0) {
    per_mille = feedback_.current_A * kt / (rated * config_.wiring.rated_torque_factor) * 1e3;
  } else if (nominal_A > 0.0) {
    per_mille = feedback_.current_A / nominal_A * 1e3;
  }
  od_.set(od::kTorqueActual, std::llround(std::clamp(per_mille, -32768.0, 32767.0)));
  const auto current_mA = std::llround(std::clamp(feedback_.current_A * 1e3, -2e9, 2e9));
  od_.set(od::kCurrentActual, current_mA);
  od_.set(od::kCurrentActualAveraged, current_mA);  // the motor models' current is already averaged
  const bool position_mode =
      mode() == Mode::kCyclicSyncPosition || mode() == Mode::kProfilePosition;
  od_.set(od::kFollowingErrorActual,
          position_mode ? static_cast<std::int32_t>(cascade_.following_error_counts()) : 0);
  // 6062 is the 32-bit view of the unwrapped demand, as 6064 is of the unwrapped position.
  od_.set(od::kPositionDemand,
          static_cast<std::int32_t>(static_cast<std::uint32_t>(
              static_cast<std::int64_t>(std::llround(cascade_.position_demand())))));
  od_.set(od::kVelocityDemand, std::llround(cascade_.velocity_reference() / kRpmToRadS));
}

// Statusword bit 10 (CiA 402-2 12.2 / 10.2): PP: the profile rests on the last set-point (none
// buffered) and the position stayed within 6067 of it for 6068 ms (6067 = FFFFFFFFh: no window);
// PV: the ramp reached 60FF and the velocity stayed within 606D of it for 606E ms. With halt
// (bit 8): the ramp to rest has ended.
void Epos4Drive::update_target_reached() {
  const Mode m = mode();
  const TrapezoidalProfile& p = cascade_.profile();
  bool settled = false;
  bool in_window = false;
  const bool halt = od_.get(od::kControlword) & canopen::cia402::cw::kHalt;
  hal::Nanos window_time = 0;
  if (!psm_.following() || (m != Mode::kProfilePosition && m != Mode::kProfileVelocity)) {
    target_reached_ = false;
    in_window_since_ = -1;
    return;
  }
  if (halt) {
    settled = p.velocity() == 0.0;
    in_window = true;
  } else if (m == Mode::kProfilePosition) {
    const std::int64_t target = setpoints_.active_target();
    settled = !setpoints_.buffered() && p.at_rest_on(static_cast<double>(target));
    const auto window = static_cast<std::uint32_t>(od_.get(od::kPositionWindow));
    in_window =
        window == 0xFFFFFFFFu || std::llabs(position_ - target) <= static_cast<long long>(window);
    window_time = od_.get(od::kPositionWindowTime) * 1'000'000;
  } else {
    const CascadeInputs in = cascade_inputs();  // the profile clamps 60FF to 607F the same way
    settled = p.velocity() == std::clamp(in.profile_target_velocity_counts,
                                         -in.profile_limits.velocity, in.profile_limits.velocity);
    const double target_rpm = static_cast<double>(od_.get(od::kTargetVelocity));
    in_window = std::abs(feedback_.velocity_rad_s / kRpmToRadS - target_rpm) <=
                static_cast<double>(od_.get(od::kVelocityWindow));
    window_time = od_.get(od::kVelocityWindowTime) * 1'000'000;
  }
  if (!(settled && in_window)) {
    in_window_since_ = -1;
    target_reached_ = false;
    return;
  }
  if (in_window_since_ < 0) in_window_since_ = now_;
  target_reached_ = now_ - in_window_since_ >= window_time;
}

// The motor model counts at the configured resolution with the motor's own sign; the drive sees
// the encoder as fitted (DriveWiring) and in its axis direction (3000:04), and only when 3000:01
// selects digital incremental encoder 1 as its position sensor.
void Epos4Drive::sense(const MotorFeedback& fb) {
  if (!powered_) return;
  const DriveWiring& w = config_.wiring;
  const double motor_sign = w.motor_reversed ? -1.0 : 1.0;
  const double configured = static_cast<double>(encoder_counts_per_turn());
  const double scale = (w.encoder_reversed ? -1.0 : 1.0) * axis_sign() *
                       (w.encoder_counts_per_turn > 0 && configured > 0.0
                            ? static_cast<double>(w.encoder_counts_per_turn) / configured
                            : 1.0);
  const bool encoder1 =
      (od_.get(od::kSensorsConfiguration) & 0xFF) == canopen::kSensorDigitalEncoder1;
  if (!have_feedback_) {  // the counter's power-up value, as the fitted encoder shows it
    last_encoder_ = fb.encoder_counts;
    sensed_exact_ = static_cast<double>(fb.encoder_counts) * scale;
    sensed_counts_ = std::llround(sensed_exact_);
    position_ = sensed_counts_;  // the counter starts where the encoder stands (6064)
    index_pulses_ = fb.index_pulses;
    have_feedback_ = true;
  }
  const std::int32_t delta = static_cast<std::int32_t>(
      static_cast<std::uint32_t>(fb.encoder_counts) - static_cast<std::uint32_t>(last_encoder_));
  last_encoder_ = fb.encoder_counts;
  if (encoder1) sensed_exact_ += static_cast<double>(delta) * scale;
  const std::int64_t sensed = std::llround(sensed_exact_);
  position_ += sensed - sensed_counts_;
  sensed_counts_ = sensed;
  if (fb.index_pulses !=
      index_pulses_) {  // the index latched at its own angle, as the drive counts
    index_pulses_ = fb.index_pulses;
    const std::int32_t behind =
        static_cast<std::int32_t>(static_cast<std::uint32_t>(fb.index_counts) -
                                  static_cast<std::uint32_t>(fb.encoder_counts));
    index_position_ = position_ + std::llround(static_cast<double>(behind) * scale);
  }
  feedback_ = fb;
  // 6064 is the free-running 32-bit counter (its power-up value included), as before wiring.
  feedback_.encoder_counts = static_cast<std::int32_t>(static_cast<std::uint32_t>(sensed_counts_));
  feedback_.velocity_rad_s = encoder1 ? fb.velocity_rad_s * scale : 0.0;
  feedback_.current_A = fb.current_A * motor_sign * axis_sign();
}

MotorCommand Epos4Drive::step(hal::Nanos now, hal::Nanos dt, const MotorFeedback& fb) {
  now_ = now;
  if (!powered_) return {};
  if (step_end_ >= 0 && now > step_end_) {
    ++stalls_;
    stalled_time_ += now - step_end_;
    longest_stall_ = std::max(longest_stall_, now - step_end_);
  }
  step_end_ = std::max(step_end_, now + dt);
  sense(fb);

  if (psm_.state() == State::kNotReadyToSwitchOn && now - power_on_time_ >= config_.init_time) {
    psm_.initialised();
  }
  if (nmt_ != NmtState::kBootUp && hb_producer_.due(now)) {
    const auto s = static_cast<std::uint8_t>(nmt_);
    emit(cob::kHeartbeat + node_, std::span<const std::uint8_t>(&s, 1));
  }
  if (hb_consumer_.poll(now)) on_heartbeat_lost();
  if (const auto abort = sdo_.poll(now)) emit(cob::kSdoTx + node_, *abort);

  supervise(feedback_);
  process_inputs(false);
  update_homing();

  cascade_out_ = cascade_.step(now, dt, cascade_inputs(), feedback_, position_, counts_per_rad());
  if (cascade_out_.stop_complete) psm_.stop_complete();
  // Fault reaction with the power stage off (605E = 0, or a fault while disabled) ends at once.
  if (psm_.state() == State::kFaultReactionActive && psm_.stop() == StopKind::kNone) {
    psm_.stop_complete();
  }
  command_.power_stage_enabled = psm_.power_stage_enabled();
  command_.current_demand_A = command_.power_stage_enabled ? cascade_out_.current_demand_A : 0.0;
  brake_.update(psm_.state() == State::kOperationEnabled, now);
  update_target_reached();

  refresh_actual_values();
  if (nmt_ == NmtState::kOperational) pdo_.poll_events(now, out_);
  // To the motor: the bridge current in the motor's own sense (reversed leads, axis polarity).
  MotorCommand to_motor = command_;
  to_motor.current_demand_A *= (config_.wiring.motor_reversed ? -1.0 : 1.0) * axis_sign();
  return to_motor;
}

}  // namespace hip::sim::epos
