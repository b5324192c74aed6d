// firmware/app/host_server.cpp: see host_server.hpp.
#include "firmware/app/host_server.hpp"

#include <cmath>

#include "firmware/app/host_command_map.hpp"
#include "firmware/model/orientation_error.hpp"

namespace hip::app {
namespace {

using control::Refusal;
using host::RefusalReason;

constexpr std::uint32_t detail_of(Refusal r, control::FaultCode f, int signal) noexcept {
  return std::uint32_t{static_cast<std::uint8_t>(r)} |
         std::uint32_t{static_cast<std::uint8_t>(f)} << 8 |
         std::uint32_t{static_cast<std::uint8_t>(signal)} << 16;
}

// A signal of the table, resolved at compile time, in the node's scalar (host_protocol.hpp).
consteval host::Field<Real> sig(std::uint32_t message_id, std::string_view name) {
  return host::field<Real>(host::signal(message_id, name));
}

Real get(const hal::CanFrame& f, const host::Field<Real>& s) noexcept { return host::read(f, s); }

// StatusLink / StatusRefusals (f.id says which): integers, written raw (no scalar arithmetic); the
// counters wrap at 16 bits.
void write_link_status(hal::CanFrame& f, const host::HostFrameGate& g) noexcept {
  using namespace host;
  const GateCounters& c = g.counters();
  auto raw16 = [](std::uint64_t v) { return static_cast<std::uint32_t>(v & 0xFFFFu); };
  if (f.id == id::kStatusLink) {
    write_raw(f, signal(id::kStatusLink, "wire_map_version"), kWireMapVersion);
    write_raw(f, signal(id::kStatusLink, "last_seq"), g.last_seq());
    write_raw(f, signal(id::kStatusLink, "bad_check"), raw16(c.bad_check));
    write_raw(f, signal(id::kStatusLink, "duplicate_seq"), raw16(c.duplicate));
    write_raw(f, signal(id::kStatusLink, "wrong_dlc"), raw16(c.wrong_length));
  } else {
    write_raw(f, signal(id::kStatusRefusals, "unknown_id"), raw16(c.unknown_id));
    write_raw(f, signal(id::kStatusRefusals, "remote"), raw16(c.remote));
    write_raw(f, signal(id::kStatusRefusals, "extended"), raw16(c.extended));
    write_raw(f, signal(id::kStatusRefusals, "stray_pieces"), raw16(c.stray_pieces));
  }
}

void put(hal::CanFrame& f, const host::Field<Real>& s, Real v) noexcept { host::write(f, s, v); }

}  // namespace

Real StatusSnapshot::tracking_error() const noexcept {
  return model::orientation_error(model::Vec3<Real>(q_desired[0], q_desired[1], q_desired[2]), q);
}

RefusalReason host_reason(Refusal r) noexcept {
  switch (r) {
    case Refusal::kNone:
      return RefusalReason::kAccepted;
    case Refusal::kNotConfigured:
    case Refusal::kNotEnabled:
    case Refusal::kAlreadyEnabled:
    case Refusal::kNotInFault:
    case Refusal::kNotMoving:
    case Refusal::kNoTable:
    case Refusal::kHomingRequired:
      return RefusalReason::kWrongMode;
    case Refusal::kFaultActive:
      return RefusalReason::kFaultActive;
    case Refusal::kBusy:
    case Refusal::kEnablePending:
      return RefusalReason::kBusy;
    case Refusal::kOutOfWorkspace:
      return RefusalReason::kOutOfWorkspace;
    case Refusal::kNearSingularity:
      return RefusalReason::kNearSingularity;
    case Refusal::kTooFast:
    case Refusal::kInfeasible:
    case Refusal::kInvalidArgument:
    case Refusal::kDurationTooShort:
      return RefusalReason::kOutOfRange;
  }
  return RefusalReason::kOutOfRange;
}

void HostServer::refuse(const hal::CanFrame& f, std::uint8_t seq, RefusalReason why,
                        std::uint32_t detail) noexcept {
  ++counters_.refused;
  if (why == RefusalReason::kMalformed) ++counters_.malformed;
  reply(f.id, seq, why, detail);
}

void HostServer::reply(std::uint32_t can_id, std::uint8_t seq, RefusalReason why,
                       std::uint32_t detail) noexcept {
  replies_.push(HostReply{can_id, seq, why, detail});
}

void HostServer::reply(const control::CommandReply& r, control::FaultCode fault) noexcept {
  if (!r.valid) return;
  if (!r.accepted) ++counters_.refused;
  reply(tag_can_id(r.id), tag_seq(r.id),
        r.accepted ? RefusalReason::kAccepted : host_reason(r.refusal),
        r.accepted ? 0u : detail_of(r.refusal, fault, 0));
}

bool HostServer::admit(const hal::CanFrame& f, control::FaultCode fault) noexcept {
  const host::Admission a = gate_.admit(f);
  if (a == host::Admission::kAdmitted) return true;
  if (a == host::Admission::kDuplicate) {
    const host::Signal* s = host::find_signal(*host::find_message(f.id), "seq");
    refuse(f, s ? f.data[s->start_byte] : 0, RefusalReason::kDuplicate,
           detail_of(Refusal::kNone, fault, 0));
  }
  return false;
}

// Only admitted frames come here (admit): known identifier, exact length, check byte, fresh seq.
void HostServer::decode(const hal::CanFrame& f, const NodeConfig& cfg, bool jog_running,
                        control::FaultCode fault) noexcept {
  ++counters_.frames;
  // The move duration command is for the HostMove that follows it at once.
  const bool keeps_duration =
      f.id == host::id::kMove ||
      (f.id == host::id::kCommand &&
       f.data[0] == static_cast<std::uint8_t>(host::Command::kMoveDuration));
  if (!keeps_duration) move_duration_ms_ = 0;
  switch (f.id) {
    case host::id::kCommand:
      return decode_command(f, cfg, fault);
    case host::id::kJog:
    case host::id::kJogAxis:
      return decode_jog(f, cfg, jog_running, fault);
    case host::id::kMove:
      return decode_move(f, fault);
    case host::id::kGain:
      return decode_gain(f, cfg, fault);
    case host::id::kTableTime:
    case host::id::kTablePose:
      return decode_table(f);
    default:
      return;
  }
}

void HostServer::decode_command(const hal::CanFrame& f, const NodeConfig&,
                                control::FaultCode fault) noexcept {
  const auto seq = static_cast<std::uint8_t>(get(f, sig(host::id::kCommand, "seq")));
  const auto cmd = static_cast<std::uint8_t>(get(f, sig(host::id::kCommand, "command")));
  const auto arg = static_cast<std::uint16_t>(get(f, sig(host::id::kCommand, "arg")));
  control::HostCommand<Real> c;
  c.id = command_tag(f.id, seq);
  if (!host::known_command(cmd)) {
    return refuse(
        f, seq, RefusalReason::kUnknownCommand,
        detail_of(Refusal::kNone, fault, host::signal_index(host::id::kCommand, "command")));
  }
  const auto wire = static_cast<host::Command>(cmd);
  switch (wire) {
    case host::Command::kEnable:
    case host::Command::kDisable:
    case host::Command::kFaultReset:
    case host::Command::kHold:
      break;
    case host::Command::kHome: {
      const auto method = static_cast<std::int16_t>(arg);
      if (method != 0 && !homing_method_planned(method)) {
        ++counters_.commands;
        return reply(f.id, seq, RefusalReason::kOutOfRange);
      }
      home_method_ = method;
      break;
    }
    case host::Command::kMoveDuration:
      ++counters_.commands;
      move_duration_ms_ = arg;
      return reply(f.id, seq, RefusalReason::kAccepted);
    case host::Command::kStep: {
      ++counters_.commands;
      const int motor = host::step_motor(arg);
      const Real a =
          static_cast<Real>(host::step_counts(arg)) * static_cast<Real>(host::kStepScale);
      if (motor < 1 || !(std::abs(a) > 0) || std::abs(a) > static_cast<Real>(control::kMaxHoldStep))
        return refuse(
            f, seq, RefusalReason::kOutOfRange,
            detail_of(Refusal::kNone, fault, host::signal_index(host::id::kCommand, "arg")));
      if (step_.pending)
        return refuse(f, seq, RefusalReason::kBusy, detail_of(Refusal::kNone, fault, 0));
      step_ = StepRequest{true, motor, a, seq};
      return;
    }
    case host::Command::kEmergencyStop:
      ++counters_.commands;
      estop_pending_ = true;  // jumps the queue
      estop_tag_ = c.id;
      return;
    case host::Command::kTableBegin:
    case host::Command::kTableFinish: {
      const bool begin = wire == host::Command::kTableBegin;
      if (arg < 2 || arg > host::kTableRows) {
        // A table reply's detail: the table status, the fault, no row.
        const control::TableStatus st = arg > host::kTableRows ? control::TableStatus::kTooManyRows
                                                               : control::TableStatus::kTooFewRows;
        return refuse(f, seq, RefusalReason::kOutOfRange,
                      std::uint32_t{static_cast<std::uint8_t>(st)} |
                          std::uint32_t{static_cast<std::uint8_t>(fault)} << 8);
      }
      ++counters_.commands;
      TableOp op;
      op.kind = begin ? TableOp::Kind::kBegin : TableOp::Kind::kFinish;
      op.count = arg;
      op.seq = seq;
      if (!table_ops_.push(op))
        refuse(f, seq, RefusalReason::kBusy, detail_of(Refusal::kNone, fault, 0));
      return;
    }
    case host::Command::kRunTrajectory:
      if (arg > 1) {
        return refuse(
            f, seq, RefusalReason::kOutOfRange,
            detail_of(Refusal::kNone, fault, host::signal_index(host::id::kCommand, "arg")));
      }
      break;
  }
  c.type = host::command_of(wire, arg);
  ++counters_.commands;
  if (!commands_.push(c)) refuse(f, seq, RefusalReason::kBusy, detail_of(Refusal::kNone, fault, 0));
}

void HostServer::decode_jog(const hal::CanFrame& f, const NodeConfig& cfg, bool jog_running,
                            control::FaultCode fault) noexcept {
  const auto seq = static_cast<std::uint8_t>(get(f, sig(host::id::kJog, "seq")));
  jog_guard_.note_frame();  // every frame of a stream, so that its continuity is seen
  model::Vec3<Real> rates(get(f, sig(host::id::kJog, "rate1")),
                          get(f, sig(host::id::kJog, "rate2")),
                          get(f, sig(host::id::kJog, "rate3")));
  const Real limit = cfg.controller.jog.max_rate;
  for (int i = 0; i < 3; ++i) {
    if (!(std::abs(rates[i]) <= limit)) {
      static constexpr int kIndex[] = {host::signal_index(host::id::kJog, "rate1"),
                                       host::signal_index(host::id::kJog, "rate2"),
                                       host::signal_index(host::id::kJog, "rate3")};
      return refuse(f, seq, RefusalReason::kOutOfRange,
                    detail_of(Refusal::kNone, fault, kIndex[i]));
    }
  }
  const control::JogFrame jf = host::jog_frame_of(f.id);
  ++counters_.jog_setpoints;
  if (jog_running && jf != jog_.frame) {
    return refuse(f, seq, RefusalReason::kBusy, detail_of(Refusal::kBusy, fault, 0));
  }
  if (!jog_running && !jog_start_pending_ && !jog_guard_.may_start()) {
    // A frame of the stream an e-stop, a fault or a disable stopped (jog_stream_guard.hpp).
    return refuse(f, seq, RefusalReason::kJogStreamStopped, detail_of(Refusal::kNone, fault, 0));
  }
  jog_.fresh = true;
  jog_.rates = rates;
  if (jog_running || jog_start_pending_) {
    if (!jog_running) jog_.frame = jf;
    return;
  }
  jog_.frame = jf;
  control::HostCommand<Real> c;
  c.type = control::CommandType::kJog;
  c.id = command_tag(f.id, seq);
  c.jog_frame = jf;
  ++counters_.commands;
  if (commands_.push(c)) {
    jog_start_pending_ = true;
  } else {
    refuse(f, seq, RefusalReason::kBusy, detail_of(Refusal::kNone, fault, 0));
  }
}

void HostServer::decode_move(const hal::CanFrame& f, control::FaultCode fault) noexcept {
  const auto seq = static_cast<std::uint8_t>(get(f, sig(host::id::kMove, "seq")));
  control::HostCommand<Real> c;
  c.type = control::CommandType::kMoveTo;
  c.id = command_tag(f.id, seq);
  c.target =
      model::Vec3<Real>(get(f, sig(host::id::kMove, "alpha")), get(f, sig(host::id::kMove, "beta")),
                        get(f, sig(host::id::kMove, "gamma")));
  c.duration = static_cast<Real>(move_duration_ms_) * Real(0.001);
  move_duration_ms_ = 0;
  ++counters_.commands;
  if (!commands_.push(c)) refuse(f, seq, RefusalReason::kBusy, detail_of(Refusal::kNone, fault, 0));
}

void HostServer::decode_gain(const hal::CanFrame& f, const NodeConfig& cfg,
                             control::FaultCode fault) noexcept {
  const auto seq = static_cast<std::uint8_t>(get(f, sig(host::id::kGain, "seq")));
  const auto axis = static_cast<std::uint8_t>(get(f, sig(host::id::kGain, "axis")));
  const auto code = static_cast<std::uint8_t>(get(f, sig(host::id::kGain, "gain")));
  const bool read = (code & host::kGainRead) != 0;
  const auto read_of = static_cast<std::uint8_t>((code >> 5) & 3u);
  const auto gain = static_cast<std::uint8_t>(read ? code & 0x1Fu : code);
  const Real value = read ? Real(0) : get(f, sig(host::id::kGain, "value"));
  if (!std::isfinite(value)) {
    return refuse(f, seq, RefusalReason::kMalformed,
                  detail_of(Refusal::kNone, fault, host::signal_index(host::id::kGain, "value")));
  }
  if (axis > 2 && (axis != 255 || read)) {
    return refuse(f, seq, RefusalReason::kOutOfRange,
                  detail_of(Refusal::kNone, fault, host::signal_index(host::id::kGain, "axis")));
  }
  if (gain > static_cast<std::uint8_t>(host::Gain::kFeedforward)) {
    return refuse(f, seq, RefusalReason::kOutOfRange,
                  detail_of(Refusal::kNone, fault, host::signal_index(host::id::kGain, "gain")));
  }
  if (read && read_of > static_cast<std::uint8_t>(host::GainReadOf::kUpperBound)) {
    return refuse(f, seq, RefusalReason::kOutOfRange,
                  detail_of(Refusal::kNone, fault, host::signal_index(host::id::kGain, "gain")));
  }
  if (read) {
    ++counters_.commands;
    if (!gains_.push(GainRequest{axis, static_cast<host::Gain>(gain), true,
                                 static_cast<host::GainReadOf>(read_of), Real(0), seq}))
      refuse(f, seq, RefusalReason::kBusy, detail_of(Refusal::kNone, fault, 0));
    return;
  }
  const GainLimits& lim = cfg.gain_limits;
  bool ok = value >= Real(0);
  for (std::size_t i = 0; i < 3 && ok; ++i) {
    if (axis != 255 && axis != i) continue;
    switch (static_cast<host::Gain>(gain)) {
      // Positive and at least the holding gain (model/gain_bounds.hpp), whatever the mode.
      case host::Gain::kKp:
        ok = value > Real(0) && value >= lim.kp_min[i] && value <= lim.kp_max[i];
        break;
      case host::Gain::kKi:
        ok = value <= lim.ki_max[i];
        break;
      case host::Gain::kKd:
        ok = value <= lim.kd_max[i];
        break;
      case host::Gain::kDerivativeCutoff:
        ok = value >= lim.cutoff_min_hz && value <= lim.cutoff_max_hz;
        break;
      // The control core has feedforward on or off (ControllerConfig::feedforward): 0 or 1.
      case host::Gain::kFeedforward:
        ok = value == Real(0) || value == Real(1);
        break;
    }
  }
  if (!ok) {
    return refuse(f, seq, RefusalReason::kOutOfRange,
                  detail_of(Refusal::kNone, fault, host::signal_index(host::id::kGain, "value")));
  }
  ++counters_.commands;
  if (!gains_.push(GainRequest{axis, static_cast<host::Gain>(gain), false,
                               host::GainReadOf::kInForce, value, seq})) {
    refuse(f, seq, RefusalReason::kBusy, detail_of(Refusal::kNone, fault, 0));
  }
}

void HostServer::decode_table(const hal::CanFrame& f) noexcept {
  using host::id::kTablePose;
  using host::id::kTableTime;
  static_assert(host::signal(kTableTime, "row").start_byte ==
                host::signal(kTablePose, "row").start_byte);
  TableOp op;
  op.count = static_cast<std::uint16_t>(host::read_raw(f, host::signal(kTableTime, "row")));
  if (f.id == kTableTime) {
    op.kind = TableOp::Kind::kTime;
    op.t = get(f, sig(kTableTime, "t"));
  } else {
    op.kind = TableOp::Kind::kPose;
    op.q = model::Vec3<Real>(get(f, sig(kTablePose, "alpha")), get(f, sig(kTablePose, "beta")),
                             get(f, sig(kTablePose, "gamma")));
  }
  if (!table_ops_.push(op)) {
    ++counters_.refused;  // lost: the upload notices the gap (row_missing) and the finish says so
  }
}

void HostServer::table_reply(std::uint8_t seq, control::TableStatus st, std::uint16_t row,
                             control::FaultCode fault) noexcept {
  using control::TableStatus;
  RefusalReason why = RefusalReason::kOutOfRange;
  switch (st) {
    case TableStatus::kOk:
      why = RefusalReason::kAccepted;
      break;
    case TableStatus::kBusy:
      why = RefusalReason::kBusy;
      break;
    case TableStatus::kOutOfWorkspace:
      why = RefusalReason::kOutOfWorkspace;
      break;
    case TableStatus::kRowMissing:
      why = RefusalReason::kMalformed;
      break;
    default:
      break;
  }
  if (why != RefusalReason::kAccepted) ++counters_.refused;
  reply(host::id::kCommand, seq, why,
        std::uint32_t{static_cast<std::uint8_t>(st)} |
            std::uint32_t{static_cast<std::uint8_t>(fault)} << 8 | std::uint32_t{row} << 16);
}

bool HostServer::take_command(control::HostCommand<Real>& out, bool& emergency_stop) noexcept {
  emergency_stop = false;
  if (estop_pending_) {
    estop_pending_ = false;
    emergency_stop = true;
    out = control::HostCommand<Real>{};
    out.type = control::CommandType::kEmergencyStop;
    out.id = estop_tag_;
    return true;
  }
  if (!commands_.pop(out)) return false;
  if (out.type == control::CommandType::kJog) jog_start_pending_ = false;
  return true;
}

JogSetpoint HostServer::take_jog() noexcept {
  JogSetpoint j = jog_;
  jog_.fresh = false;
  return j;
}

hal::CanFrame HostServer::status_frame(int slot, const StatusSnapshot& s) const noexcept {
  using namespace host;
  static constexpr std::uint32_t kIds[] = {id::kStatusMode,     id::kStatusPose,   id::kStatusTheta,
                                           id::kStatusTorque,   id::kStatusTiming, id::kStatusLink,
                                           id::kStatusRefusals, id::kStatusDrives};
  const Message& m = *find_message(kIds[slot]);
  hal::CanFrame f = make_frame(m);
  switch (slot) {
    case 0:
      put(f, sig(id::kStatusMode, "mode"), static_cast<Real>(s.mode));
      put(f, sig(id::kStatusMode, "fault_axis"), static_cast<Real>(s.fault_axis));
      put(f, sig(id::kStatusMode, "fault_code"), static_cast<Real>(s.first_fault));
      put(f, sig(id::kStatusMode, "drive_flags"),
          static_cast<Real>(s.drive_flags | (s.planning ? kFlagPlanning : 0u)));
      put(f, sig(id::kStatusMode, "fault_count"), static_cast<Real>(s.fault_count));
      put(f, sig(id::kStatusMode, "cycle"),
          static_cast<Real>(static_cast<std::uint32_t>(s.cycle & 0xFFFF)));
      break;
    case 1:
      put(f, sig(id::kStatusPose, "alpha"), static_cast<Real>(s.q[0]));
      put(f, sig(id::kStatusPose, "beta"), static_cast<Real>(s.q[1]));
      put(f, sig(id::kStatusPose, "gamma"), static_cast<Real>(s.q[2]));
      put(f, sig(id::kStatusPose, "tracking_error"), s.tracking_error());
      break;
    case 2:
      put(f, sig(id::kStatusTheta, "theta1"), static_cast<Real>(s.theta[0]));
      put(f, sig(id::kStatusTheta, "theta2"), static_cast<Real>(s.theta[1]));
      put(f, sig(id::kStatusTheta, "theta3"), static_cast<Real>(s.theta[2]));
      put(f, sig(id::kStatusTheta, "progress"), static_cast<Real>(s.progress));
      break;
    case 3:
      put(f, sig(id::kStatusTorque, "torque1"), static_cast<Real>(s.torque[0]));
      put(f, sig(id::kStatusTorque, "torque2"), static_cast<Real>(s.torque[1]));
      put(f, sig(id::kStatusTorque, "torque3"), static_cast<Real>(s.torque[2]));
      put(f, sig(id::kStatusTorque, "bus_load"), static_cast<Real>(s.bus_load_pct));
      break;
    case 5:
    case 6:
      write_link_status(f, gate_);
      break;
    case 7:
      put(f, sig(id::kStatusDrives, "drive1"), static_cast<Real>(s.drive_state[0]));
      put(f, sig(id::kStatusDrives, "drive2"), static_cast<Real>(s.drive_state[1]));
      put(f, sig(id::kStatusDrives, "drive3"), static_cast<Real>(s.drive_state[2]));
      put(f, sig(id::kStatusDrives, "recovery"), static_cast<Real>(s.recovery));
      put(f, sig(id::kStatusDrives, "singularity"), static_cast<Real>(s.singularity));
      put(f, sig(id::kStatusDrives, "singularity_margin"), s.singularity_margin);
      put(f, sig(id::kStatusDrives, "unpowered_motion"), static_cast<Real>(s.unpowered_motion));
      break;
    default:
      put(f, sig(id::kStatusTiming, "compute_mean"), static_cast<Real>(s.compute_mean));
      put(f, sig(id::kStatusTiming, "compute_max"), static_cast<Real>(s.compute_max));
      put(f, sig(id::kStatusTiming, "jitter_p99"), static_cast<Real>(s.jitter_p99));
      put(f, sig(id::kStatusTiming, "deadline_misses"), static_cast<Real>(s.deadline_misses));
      break;
  }
  return f;
}

bool HostServer::next_frame(const StatusSnapshot& s, hal::CanFrame& out,
                            bool period_busy) noexcept {
  if (period_busy && yields_in_a_row_ < kMaxYieldsInARow) {
    ++yields_in_a_row_;
    ++counters_.periods_yielded;
    return false;  // the slot is kept for the next period
  }
  yields_in_a_row_ = 0;
  const int slot = slot_;
  slot_ = (slot_ + 1) % kStatusSlots;
  HostReply r;
  if (replies_.pop(r)) {
    using host::id::kReply;
    out = host::make_frame(*host::find_message(kReply));
    put(out, sig(kReply, "command_id"), static_cast<Real>(r.command_id));
    put(out, sig(kReply, "seq"), static_cast<Real>(r.seq));
    put(out, sig(kReply, "result"), static_cast<Real>(r.result));
    host::write_raw(out, host::signal(kReply, "detail"), r.detail);  // a bit field: raw
    ++counters_.replies_sent;
    return true;
  }
  int which = mode_due_ ? 0 : slot;
  if (which == kStatusSlots - 1) {
    // StatusLink, StatusRefusals, StatusDrives in turn, and StatusHoming (one axis a turn) once
    // the home command ran: a calibrated node's traffic does not change.
    const int turns = kSixthSlotMessages + (s.homing.state == HomingState::kNotRun ? 0 : 1);
    if (sixth_turn_ >= turns) sixth_turn_ = 0;
    const int turn = sixth_turn_;
    sixth_turn_ = turn + 1 == turns ? 0 : turn + 1;
    if (turn == kSixthSlotMessages) {
      out = homing_status_frame(s.homing, homing_axis_);
      homing_axis_ = static_cast<std::uint8_t>((homing_axis_ + 1) % 3);
      ++counters_.status_sent;
      return true;
    }
    which += turn;
  }
  mode_due_ = false;
  out = status_frame(which, s);
  ++counters_.status_sent;
  return true;
}

}  // namespace hip::app
