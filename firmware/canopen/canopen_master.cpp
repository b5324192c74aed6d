// firmware/canopen/canopen_master.cpp: see canopen_master.hpp for the API and the cycle order.
#include "firmware/canopen/canopen_master.hpp"

namespace hip::canopen {
namespace {
// Frames handled per collect()/drain call at most: a flooded bus cannot stall the cycle.
constexpr std::size_t kMaxFramesPerPoll = 256;
}  // namespace

CanopenMaster::CanopenMaster(hal::CanBus& bus, const MasterConfig& config) noexcept
    : bus_(&bus), cfg_(config) {
  count_ = config.drive_count <= kMaxDrives ? config.drive_count : 0;
  const PdoLayout& l = cfg_.drive_params.layout;
  bool ok = config.drive_count >= 1 && config.drive_count <= kMaxDrives;
  for (std::size_t i = 0; i < l.tpdo_count; ++i)
    ok = ok && validate_tpdo_mapping(l.tpdo[i].mapping) == PdoStatus::kOk;
  for (std::size_t i = 0; i < l.rpdo_count; ++i)
    ok = ok && validate_rpdo_mapping(l.rpdo[i].mapping) == PdoStatus::kOk;
  probe_layout_ = with_torque_actual(l);
  probe_available_ = l.tpdo_count >= 1 &&
                     probe_layout_.tpdo[0].mapping.count == l.tpdo[0].mapping.count + 1 &&
                     validate_tpdo_mapping(probe_layout_.tpdo[0].mapping) == PdoStatus::kOk;
  for (std::size_t i = 0; i < count_; ++i) {
    Slot& s = slots_[i];
    s.setup = config.drives[i];
    s.setup.units.counts_per_turn = static_cast<std::int32_t>(4 * cfg_.drive_params.encoder_pulses);
    s.setup.units.rated_torque = static_cast<Real>(1e-6 * cfg_.drive_params.rated_torque_uNm());
    const NodeId n = s.setup.node;
    ok = ok && n >= 1 && n <= kMaxNodeId && n != cfg_.drive_params.controller_node &&
         s.setup.units.counts_per_turn > 0 && s.setup.units.gear_ratio > 0 &&
         s.setup.units.rated_torque > 0;
    for (std::size_t j = 0; j < i; ++j) ok = ok && slots_[j].setup.node != n;
    s.sdo.attach(bus, n, cfg_.sdo_timeout);
    s.heartbeat =
        HeartbeatConsumer(n, cfg_.drive_heartbeat_timeout_ms, cfg_.drive_params.drive_heartbeat_ms);
    s.emcy = EmcyConsumer(n);
    s.cia402 = Cia402Drive(cfg_.transition_timeout);
    s.table = build_drive_config(cfg_.drive_params, n);
    ok = ok && !s.table.overflow;
  }
  heartbeat_ = HeartbeatProducer(cfg_.drive_params.controller_node, cfg_.controller_heartbeat_ms);
  layout_valid_ = ok;
  slot_of_node_.fill(kNoSlot);
  for (std::size_t i = count_; i-- > 0;) {
    const NodeId n = slots_[i].setup.node;
    if (n <= kMaxNodeId) slot_of_node_[n] = static_cast<std::uint8_t>(i);
    slots_[i].rad_per_count = slots_[i].setup.units.rad_per_count();
    slots_[i].layout = &cfg_.drive_params.layout;
  }
  if (!ok) fail(MasterError::kBadConfig, 0);
}

void CanopenMaster::fail(MasterError e, std::size_t drive) noexcept {
  if (error_.code == MasterError::kNone) {
    error_.code = e;
    error_.drive = static_cast<std::uint8_t>(drive);
    error_.node = drive < count_ ? slots_[drive].setup.node : 0;
    if (e == MasterError::kConfigFailed || e == MasterError::kIdentityMismatch) {
      error_.config = slots_[drive].configurator.failure();
    }
  }
  phase_ = MasterPhase::kFailed;
}

bool CanopenMaster::send(const hal::CanFrame& f) noexcept {
  if (bus_->send(f) == hal::SendStatus::kOk) return true;
  ++counters_.send_failures;
  return false;
}

void CanopenMaster::start(hal::Nanos now) noexcept {
  if (phase_ == MasterPhase::kFailed) return;
  phase_ = MasterPhase::kStartingUp;
  for (std::size_t i = 0; i < count_; ++i) {
    slots_[i].boot = Boot::kWaiting;
    slots_[i].boot_deadline = now + cfg_.boot_timeout;
  }
}

void CanopenMaster::handle_frame(const hal::CanFrame& f, hal::Nanos now) noexcept {
  ++counters_.frames_received;
  if (f.extended || f.rtr) {
    ++counters_.frames_unhandled;
    return;
  }
  // Every identifier the master consumes is a function code (a multiple of 0x80) plus the node
  // id (CiA 301 7.3.3, the pre-defined connection set), so the low 7 bits name the only drive
  // whose frames it can be: one slot is examined, not every slot in turn.
  const std::uint8_t slot = f.id <= 0x7FFu ? slot_of_node_[f.id & 0x7Fu] : kNoSlot;
  if (slot != kNoSlot) {
    Slot& s = slots_[slot];
    const NodeId n = s.setup.node;
    if (f.id == cob::kSdoTx + n) {
      // One request is outstanding at a time, so one answer; a second one before end_cycle is
      // stray and overwrites (the client then sees a protocol error, as it should).
      s.sdo_rx = f;
      s.sdo_rx_pending = true;
      return;
    }
    if (const auto ev = s.heartbeat.process(f, now)) {
      s.fb.nmt = s.heartbeat.state();
      s.fb.heartbeat_missed = s.heartbeat.missed();
      if (*ev == HeartbeatConsumer::Event::kBootUp) {
        s.bootup_seen = true;
        if (s.boot != Boot::kWaiting && phase_ != MasterPhase::kStartingUp) {
          // Its configuration and its power state are gone (a reboot comes up pre-operational,
          // switch on disabled): no PDOs from or to it until it is configured again; the others
          // keep their cycle. The application sees the drive as not started (and its feedback
          // as missing) and must not enable it before it is (see rebooted()).
          restart_slot(s);
          ++s.fb.reboots;
        }
      } else if (*ev != HeartbeatConsumer::Event::kNone) {
        s.bootup_seen = true;  // a running drive: present, maybe not in pre-operational
      }
      return;
    }
    const PdoLayout& l = *s.layout;
    if (f.id == cob::kEmcy + n) {
      if (s.emcy.process(f, now) && s.emcy.last().code != 0) {
        s.cia402.on_emcy(s.emcy.last().code);
        s.fb.last_emcy = s.emcy.last().code;
        s.fb.emcy_count = s.emcy.count();
      }
      return;
    }
    for (std::size_t c = 0; c < l.tpdo_count; ++c) {
      const PdoChannel& ch = l.tpdo[c];
      if (f.id != cob::tpdo(ch.number, n)) continue;
      TpdoValues v{};
      const std::span<const std::uint8_t> data(f.data.data(), f.len);
      if ((layout_valid_ ? decode_validated_tpdo(ch.mapping, data, v)
                         : decode_tpdo(ch.mapping, data, v)) != PdoStatus::kOk) {
        ++s.fb.pdo_errors;
        return;
      }
      if (ch.cyclic() && draining_late_) {
        ++s.fb.tpdo_late;  // belongs to the previous SYNC: counted, never used as fresh
        return;
      }
      if (!ch.cyclic() && ch.event_timer_ms != 0) {
        // Sent at least every event_timer_ms (on change sooner): a longer gap is a lost frame.
        s.fb.statusword_missed += missed_periods(
            s.last_status_frame, now, ch.event_timer_ms * kNanosPerMs, s.status_frame_seen);
        s.last_status_frame = now;
        s.status_frame_seen = true;
      }
      if ((v.present & TpdoValues::kStatusword) != 0) {
        s.cia402.on_statusword(v.statusword, now);
        s.fb.statusword = v.statusword;
        s.fb.state = s.cia402.state();
        s.fb.statusword_time = now;
        ++s.fb.statusword_updates;
      }
      if (ch.cyclic()) {
        if (s.fb.fresh) ++s.fb.tpdo_duplicate;
        if ((v.present & TpdoValues::kPositionActual) != 0) {
          s.fb.position_counts = v.position_actual;
          s.fb.theta = counts_to_rad(v.position_actual, s.setup.units.zero_offset, s.rad_per_count);
        }
        if ((v.present & TpdoValues::kTorqueActual) != 0) {
          s.fb.torque_actual = permille_to_torque(v.torque_actual, s.setup.units);
          s.fb.torque_fresh = s.expect_tpdo;
        }
        s.fb.fresh = s.expect_tpdo;
        ++s.fb.tpdo_received;
      }
      return;
    }
  }
  ++counters_.frames_unhandled;
}

void CanopenMaster::restart_slot(Slot& s) noexcept {
  s.boot = Boot::kWaiting;
  s.bootup_seen = true;  // the boot-up itself: configuration starts in the next end_cycle
  s.boot_tries = 0;
  s.status_timeouts = 0;
  s.fb.started = false;
  s.fb.fresh = false;
  s.expect_tpdo = false;
  s.cia402 = Cia402Drive(cfg_.transition_timeout);  // goal switch on disabled, no stale error
  s.fb.state = cia402::State::kUnknown;
  s.cw_sent = false;
  s.target_permille = 0;
  s.status_frame_seen = false;
  s.sdo.attach(*bus_, s.setup.node, cfg_.sdo_timeout);  // an open transfer died with the drive
  s.sdo_rx_pending = false;
  s.layout = &cfg_.drive_params.layout;  // a reboot lost any remap
  s.fb.remapping = false;
  if (probe_ >= 0 && &slots_[static_cast<std::size_t>(probe_)] == &s) probe_ = kNoProbe;
}

bool CanopenMaster::request_torque_probe(int drive) noexcept {
  if (drive != kNoProbe &&
      (!probe_available_ || drive < 0 || static_cast<std::size_t>(drive) >= count_))
    return false;
  probe_target_ = drive;
  return true;
}

bool CanopenMaster::remapping() const noexcept {
  if (probe_ != probe_target_) return true;
  for (std::size_t i = 0; i < count_; ++i)
    if (slots_[i].fb.remapping) return true;
  return false;
}

// One remap at a time: first the drive that has the probe back to the configured layout, then
// the requested one to the probe's.
void CanopenMaster::schedule_remap(hal::Nanos now) noexcept {
  if (probe_ == probe_target_) return;
  for (std::size_t i = 0; i < count_; ++i)
    if (slots_[i].fb.remapping) return;
  const bool back = probe_ != kNoProbe;
  const auto i = static_cast<std::size_t>(back ? probe_ : probe_target_);
  Slot& s = slots_[i];
  if (s.boot != Boot::kStarted || s.sdo.busy()) return;  // a service transfer finishes first
  s.next_layout = back ? &cfg_.drive_params.layout : &probe_layout_;
  if (!send(nmt_frame(NmtCommand::kEnterPreOperational, s.setup.node))) return;
  s.boot = Boot::kConfiguring;
  s.fb.remapping = true;
  s.fb.fresh = false;
  s.fb.torque_fresh = false;
  s.expect_tpdo = false;
  s.status_frame_seen = false;  // the statusword's event timer pauses in pre-operational
  remap_table_ = build_tpdo_remap(s.next_layout->tpdo[0], s.setup.node);
  s.configurator.start(remap_table_, s.sdo, now);
}

void CanopenMaster::drain(hal::Nanos now, bool late) noexcept {
  draining_late_ = late;
  hal::CanFrame f{};
  for (std::size_t k = 0; k < kMaxFramesPerPoll; ++k) {
    const hal::RecvResult r = bus_->receive(f, now);
    if (r.status == hal::RecvStatus::kFrame) {
      handle_frame(f, now);
    } else if (r.status == hal::RecvStatus::kError) {
      ++counters_.bus_errors;
    } else {
      break;
    }
  }
  draining_late_ = false;
}

void CanopenMaster::begin_cycle(hal::Nanos now) noexcept {
  ++counters_.cycles;
  drain(now, true);
  for (std::size_t i = 0; i < count_; ++i) {
    Slot& s = slots_[i];
    if (s.expect_tpdo && !s.fb.fresh) ++s.fb.tpdo_missed;
    s.fb.fresh = false;
    s.fb.torque_fresh = false;
    s.expect_tpdo = false;
    if (s.heartbeat.check(now)) s.cia402.on_heartbeat_lost(now);
    s.fb.heartbeat_lost = s.heartbeat.lost();
    s.fb.error = s.cia402.error();
  }
  if (phase_ == MasterPhase::kOperational) {
    if (sync_.produce(*bus_) == hal::SendStatus::kOk) {
      ++counters_.syncs_sent;
      for (std::size_t i = 0; i < count_; ++i)
        slots_[i].expect_tpdo = slots_[i].boot == Boot::kStarted;
    } else {
      ++counters_.send_failures;
    }
  }
  const NmtState own =
      phase_ == MasterPhase::kOperational ? NmtState::kOperational : NmtState::kPreOperational;
  if (phase_ != MasterPhase::kIdle) heartbeat_.poll(*bus_, own, now);
}

bool CanopenMaster::all_fresh() const noexcept {
  for (std::size_t i = 0; i < count_; ++i) {
    if (slots_[i].expect_tpdo && !slots_[i].fb.fresh) return false;
  }
  return true;
}

bool CanopenMaster::all_enabled() const noexcept {
  if (count_ == 0) return false;
  for (std::size_t i = 0; i < count_; ++i) {
    if (!slots_[i].cia402.operation_enabled()) return false;
  }
  return true;
}

bool CanopenMaster::collect(hal::Nanos now, hal::Nanos deadline) noexcept {
  hal::CanFrame f{};
  for (std::size_t k = 0; k < kMaxFramesPerPoll && !all_fresh(); ++k) {
    const hal::RecvResult r = bus_->receive(f, deadline);
    if (r.status == hal::RecvStatus::kFrame) {
      handle_frame(f, now);
    } else if (r.status == hal::RecvStatus::kError) {
      ++counters_.bus_errors;
    } else {
      break;
    }
  }
  for (std::size_t i = 0; i < count_; ++i) slots_[i].fb.error = slots_[i].cia402.error();
  return all_fresh();
}

void CanopenMaster::set_targets(std::span<const Real> tau) noexcept {
  for (std::size_t i = 0; i < count_ && i < tau.size(); ++i) {
    slots_[i].target_permille = torque_to_permille(tau[i], slots_[i].setup.units);
  }
}

void CanopenMaster::send_cyclic(Slot& s, hal::Nanos now) noexcept {
  const std::uint16_t cw = s.cia402.update(now);
  // A lost heartbeat alone is no reason to drop the torque: while the drive's TPDOs arrive it
  // answers, and the controller's hold reaction (control/fault_codes.hpp) keeps it holding.
  const bool torque_allowed =
      s.cia402.operation_enabled() && s.cia402.goal() == DriveGoal::kOperationEnabled &&
      (!s.cia402.has_error() || s.cia402.error().code == DriveError::kHeartbeatLost);
  RpdoValues v{};
  v.controlword = cw;
  v.target_torque = torque_allowed ? s.target_permille : std::int16_t{0};
  const PdoLayout& l = *s.layout;
  for (std::size_t c = 0; c < l.rpdo_count; ++c) {
    const PdoChannel& ch = l.rpdo[c];
    if (!ch.cyclic()) {
      const bool due = !s.cw_sent || cw != s.last_cw ||
                       (!s.cia402.at_goal() && now - s.cw_time >= cfg_.controlword_resend);
      if (!due) continue;
    }
    hal::CanFrame f{};
    f.id = cob::rpdo(ch.number, s.setup.node);
    if (encode_validated_rpdo(ch.mapping, v, f) != PdoStatus::kOk)
      continue;  // send_cyclic runs only once validated
    if (!send(f)) continue;
    if (ch.cyclic()) {
      ++counters_.rpdos_sent;
    } else {
      ++counters_.controlwords_sent;
      s.cw_sent = true;
      s.last_cw = cw;
      s.cw_time = now;
    }
  }
}

void CanopenMaster::serve_sdo(Slot& s, hal::Nanos now) noexcept {
  if (s.sdo_rx_pending) {
    s.sdo_rx_pending = false;
    (void)s.sdo.process(s.sdo_rx, now);
  }
  s.sdo.poll(now);
}

void CanopenMaster::startup_step(Slot& s, std::size_t i, hal::Nanos now) noexcept {
  serve_sdo(s, now);
  switch (s.boot) {
    case Boot::kWaiting:
      if (s.bootup_seen) {
        const NmtState st = s.heartbeat.state();
        if (st != NmtState::kBootUp && st != NmtState::kPreOperational) {
          (void)send(nmt_frame(NmtCommand::kEnterPreOperational, s.setup.node));
        }
        s.boot = Boot::kConfiguring;
        s.configurator.start(s.table, s.sdo, now);
      } else if (now >= s.boot_deadline) {
        if (s.boot_tries >= cfg_.boot_retries) {
          s.boot = Boot::kFailed;
          fail(MasterError::kBootTimeout, i);
          return;
        }
        ++s.boot_tries;
        (void)send(nmt_frame(NmtCommand::kResetCommunication, s.setup.node));
        s.boot_deadline = now + cfg_.boot_timeout;
      }
      break;
    case Boot::kConfiguring: {
      const auto st = s.configurator.advance(s.sdo, now);
      if (st == DriveConfigurator::Status::kFailed) {
        s.boot = Boot::kFailed;
        fail(s.configurator.failure().identity ? MasterError::kIdentityMismatch
                                               : MasterError::kConfigFailed,
             i);
      } else if (st == DriveConfigurator::Status::kDone) {
        s.boot = Boot::kReadingStatus;
        s.status_timeouts = 0;
        (void)s.sdo.upload(od::kStatusword, now);
      }
      break;
    }
    case Boot::kReadingStatus:
      if (s.sdo.state() == SdoState::kDone) {
        s.cia402.on_statusword(static_cast<std::uint16_t>(s.sdo.data_u32()), now);
        // Found holding the joint by itself (Quick stop active, 605A = 6: its reaction to a lost
        // master, 6007): it keeps holding until the application enables it (transition 16);
        // the start-up goal "switch on disabled" would switch its power off and drop the joint.
        if (s.cia402.state() == cia402::State::kQuickStopActive) s.cia402.quick_stop(now);
        s.fb.statusword = s.cia402.statusword();
        s.fb.state = s.cia402.state();
        s.fb.statusword_time = now;
        if (s.fb.remapping) {  // the torque probe's remap is done: decode by the new mapping
          s.layout = s.next_layout;
          s.fb.remapping = false;
          probe_ = s.layout == &probe_layout_ ? static_cast<int>(i) : kNoProbe;
        }
        (void)send(nmt_frame(NmtCommand::kStart, s.setup.node));
        s.boot = Boot::kStarted;
        s.fb.started = true;
      } else if (s.sdo.state() == SdoState::kFailed && s.sdo.result().error == SdoError::kTimeout &&
                 s.status_timeouts < DriveConfigurator::kTimeoutRetries) {
        ++s.status_timeouts;
        (void)s.sdo.upload(od::kStatusword, now);
      } else if (s.sdo.state() == SdoState::kFailed) {
        s.boot = Boot::kFailed;
        fail(MasterError::kConfigFailed, i);
        error_.config = ConfigFailure{s.table.count,        od::kStatusword,      true, false,
                                      s.sdo.result().error, s.sdo.result().abort, 0,    0};
      }
      break;
    case Boot::kStarted:
    case Boot::kFailed:
      break;
  }
}

void CanopenMaster::end_cycle(hal::Nanos now) noexcept {
  if (phase_ == MasterPhase::kStartingUp) {
    bool all_started = count_ > 0;
    for (std::size_t i = 0; i < count_ && phase_ == MasterPhase::kStartingUp; ++i) {
      startup_step(slots_[i], i, now);
      all_started = all_started && slots_[i].boot == Boot::kStarted;
    }
    if (phase_ == MasterPhase::kStartingUp && all_started) phase_ = MasterPhase::kOperational;
    return;
  }
  if (phase_ != MasterPhase::kOperational) return;
  for (std::size_t i = 0; i < count_; ++i) {
    if (slots_[i].boot == Boot::kStarted) send_cyclic(slots_[i], now);
  }
  for (std::size_t i = 0; i < count_; ++i) {  // SDO after the PDOs: service, or a reconfiguration
    Slot& s = slots_[i];
    if (s.boot == Boot::kStarted || s.boot == Boot::kFailed) {
      serve_sdo(s, now);
    } else {
      startup_step(s, i, now);  // a rebooted drive (its failure fails the master, as at start-up)
    }
  }
  if (phase_ == MasterPhase::kOperational) schedule_remap(now);
  for (std::size_t i = 0; i < count_; ++i) slots_[i].fb.error = slots_[i].cia402.error();
}

}  // namespace hip::canopen
