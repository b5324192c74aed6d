// firmware/canopen/drive_config.cpp: see drive_config.hpp.
#include "firmware/canopen/drive_config.hpp"

namespace hip::canopen {
namespace {

struct Builder {
  ConfigTable t{};
  void add(ObjectAddress a, std::uint8_t size, std::uint32_t v, bool check_only = false) noexcept {
    if (t.count >= kMaxConfigSteps) {
      t.overflow = true;
      return;
    }
    t.steps[t.count++] = ConfigStep{a, size, v, check_only};
  }
};

const PdoChannel* find(const std::array<PdoChannel, kMaxPdoChannels>& chans, std::uint8_t count,
                       int number) noexcept {
  for (std::size_t i = 0; i < count && i < chans.size(); ++i) {
    if (chans[i].number == number) return &chans[i];
  }
  return nullptr;
}

void add_pdo(Builder& b, const PdoChannel* ch, std::uint16_t comm, std::uint16_t map,
             std::uint32_t cob_id, bool tpdo) noexcept {
  const std::uint32_t base = tpdo ? cob_id | cob::kPdoNoRtrBit : cob_id;
  b.add({comm, 1}, 4, base | cob::kPdoInvalidBit);
  if (ch == nullptr) return;  // unused: stays disabled
  b.add({map, 0}, 1, 0);
  for (std::size_t i = 0; i < ch->mapping.count; ++i) {
    const PdoEntry& e = ch->mapping.entries[i];
    b.add({map, static_cast<std::uint8_t>(i + 1)}, 4, pdo_map_entry(e.object, e.bits));
  }
  b.add({map, 0}, 1, ch->mapping.count);
  b.add({comm, 2}, 1, ch->transmission_type);
  if (tpdo && !ch->cyclic()) b.add({comm, 3}, 2, ch->inhibit_100us);
  if (tpdo && ch->event_timer_ms != 0) b.add({comm, 5}, 2, ch->event_timer_ms);
  b.add({comm, 1}, 4, base);
}

}  // namespace

ConfigTable build_drive_config(const DriveConfigParams& p, NodeId node) noexcept {
  Builder b;
  b.add(od::kDeviceType, 4, p.device_type, true);
  b.add(od::kVendorId, 4, p.vendor_id, true);
  b.add(od::kProductCode, 4, p.product_code, true);
  // Motor type and sensors first: the EPOS4 interprets the motor data by the motor type.
  b.add(od::kMotorType, 2, p.motor_type);
  b.add(od::kSensorsConfiguration, 4, p.sensors);
  b.add(od::kAxisConfigurationMisc, 4, p.axis_misc);
  b.add(od::kEncoderPulses, 4, p.encoder_pulses);
  b.add(od::kEncoderType, 2, p.encoder_type);
  b.add(od::kNominalCurrent, 4, p.nominal_current_mA);
  b.add(od::kTorqueConstant, 4, p.torque_constant_uNm_per_A);
  b.add(od::kOutputCurrentLimit, 4, p.current_limit_mA);
  b.add(od::kThermalTimeConstant, 2, p.thermal_time_constant_ds);
  b.add(od::kMotorResistance, 4, p.resistance_mOhm);
  b.add(od::kMotorInductance, 2, p.inductance_uH);
  const CurrentLoopGains g = p.current_gains();
  b.add(od::kCurrentPGain, 4, g.p_uV_per_A);
  b.add(od::kCurrentIGain, 4, g.i_uV_per_A_ms);
  b.add(od::kMotorRatedTorque, 4, p.rated_torque_uNm());
  b.add(od::kModesOfOperation, 1, static_cast<std::uint8_t>(p.mode));
  b.add(od::kInterpolationPeriodValue, 1, p.interpolation_value);
  b.add(od::kInterpolationPeriodIndex, 1, static_cast<std::uint8_t>(p.interpolation_index));
  b.add(od::kQuickStopOption, 2, p.quick_stop_option);
  b.add(od::kAbortConnectionOption, 2, p.abort_connection_option);
  b.add(od::kProducerHeartbeat, 2, p.drive_heartbeat_ms);
  b.add({od::kConsumerHeartbeat, 1}, 4,
        consumer_heartbeat_entry(p.controller_node, p.drive_consumer_ms));
  for (int n = 1; n <= 4; ++n) {
    const auto off = static_cast<std::uint16_t>(n - 1);
    add_pdo(b, find(p.layout.rpdo, p.layout.rpdo_count, n),
            static_cast<std::uint16_t>(od::kRpdoCommBase + off),
            static_cast<std::uint16_t>(od::kRpdoMapBase + off), cob::rpdo(n, node), false);
  }
  for (int n = 1; n <= 4; ++n) {
    const auto off = static_cast<std::uint16_t>(n - 1);
    add_pdo(b, find(p.layout.tpdo, p.layout.tpdo_count, n),
            static_cast<std::uint16_t>(od::kTpdoCommBase + off),
            static_cast<std::uint16_t>(od::kTpdoMapBase + off), cob::tpdo(n, node), true);
  }
  return b.t;
}

ConfigTable build_tpdo_remap(const PdoChannel& ch, NodeId node) noexcept {
  Builder b;
  const auto off = static_cast<std::uint16_t>(ch.number - 1);
  add_pdo(b, &ch, static_cast<std::uint16_t>(od::kTpdoCommBase + off),
          static_cast<std::uint16_t>(od::kTpdoMapBase + off), cob::tpdo(ch.number, node), true);
  return b.t;
}

void DriveConfigurator::start(const ConfigTable& table, SdoClient& sdo, hal::Nanos now) noexcept {
  table_ = &table;
  index_ = 0;
  verifying_ = false;
  refused_pending_ = false;
  kept_values_ = 0;
  step_timeouts_ = 0;
  retried_ = 0;
  failure_ = ConfigFailure{};
  status_ = Status::kRunning;
  if (table.overflow) {
    failure_.sdo = SdoError::kTooLarge;
    status_ = Status::kFailed;
    return;
  }
  issue(sdo, now);
}

void DriveConfigurator::issue(SdoClient& sdo, hal::Nanos now) noexcept {
  if (index_ >= table_->count) {
    status_ = Status::kDone;
    return;
  }
  const ConfigStep& s = table_->steps[index_];
  if (s.check_only) verifying_ = true;
  const bool ok =
      verifying_ ? sdo.upload(s.object, now) : sdo.download_u32(s.object, s.value, s.size, now);
  if (!ok) fail_from(sdo);
}

void DriveConfigurator::fail_from(const SdoClient& sdo) noexcept {
  const ConfigStep& s = table_->steps[index_];
  failure_ = ConfigFailure{
      index_,  s.object, verifying_, s.check_only, sdo.result().error, sdo.result().abort,
      s.value, 0};
  status_ = Status::kFailed;
}

DriveConfigurator::Status DriveConfigurator::advance(SdoClient& sdo, hal::Nanos now) noexcept {
  if (status_ != Status::kRunning || sdo.busy()) return status_;
  if (sdo.state() == SdoState::kFailed) {
    if (sdo.result().error == SdoError::kTimeout && step_timeouts_ < kTimeoutRetries) {
      ++step_timeouts_;
      ++retried_;
      issue(sdo, now);
      return status_;
    }
    if (!verifying_ && sdo.result().error == SdoError::kServerAbort &&
        sdo.result().abort == SdoAbort::kDeviceState) {
      // The drive refuses motor data while its power stage is on: one holding the joint by
      // itself after its master was lost (6007, 605A). It keeps the configuration a master gave
      // it; the read-back decides: the same value passes, another fails with this refusal.
      refused_ = ConfigFailure{index_,
                               table_->steps[index_].object,
                               false,
                               false,
                               sdo.result().error,
                               sdo.result().abort,
                               table_->steps[index_].value,
                               0};
      refused_pending_ = true;
      verifying_ = true;
      issue(sdo, now);
      return status_;
    }
    fail_from(sdo);
    return status_;
  }
  if (sdo.state() != SdoState::kDone) return status_;
  step_timeouts_ = 0;
  const ConfigStep& s = table_->steps[index_];
  if (!verifying_) {
    verifying_ = true;
  } else {
    const std::uint32_t mask = s.size >= 4 ? 0xFFFFFFFFu : (1u << (8 * s.size)) - 1u;
    const std::uint32_t read = sdo.data_u32() & mask;
    if (sdo.data().size() != s.size || read != (s.value & mask)) {
      failure_ = ConfigFailure{index_,          s.object,        true,    s.check_only,
                               SdoError::kNone, SdoAbort::kNone, s.value, read};
      if (refused_pending_) failure_ = refused_;
      status_ = Status::kFailed;
      return status_;
    }
    if (refused_pending_) ++kept_values_;
    refused_pending_ = false;
    verifying_ = false;
    ++index_;
  }
  issue(sdo, now);
  return status_;
}

}  // namespace hip::canopen
