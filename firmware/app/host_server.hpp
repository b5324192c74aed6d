// firmware/app/host_server.hpp: the controller's side of the host protocol (host_protocol.hpp is
// the table): decodes and range-checks host frames, queues what the control core must decide,
// answers every command with a ControllerReply, and schedules the status frames within the bus
// budget. Fixed-size queues, no heap, no I/O: the node calls it in the host stage of the cycle.
//
// Admission first (host_frame_check.hpp): a frame reaches the decoders only with the right length,
// its check byte and a fresh seq; everything else is counted (StatusLink, StatusRefusals).
//
// Commands. HostCommand (0x680) enable / disable / fault reset / emergency stop / hold (stop the
// motion) / run trajectory (arg 0 paper eq. 36, 1 the loaded table) / move duration (for the next
// HostMove; any other command, or the next HostMove, uses it up); HostMove (0x682) a minimum-jerk
// move to q; HostJog (0x681 per motor, 0x68F per platform axis) a jog setpoint: the first one that
// finds no jog running starts one (and is answered), the following ones are setpoints and the
// keepalive (not answered: they stream at the host's rate; a refused one is answered every time),
// except a frame that continues a stream an e-stop, a fault or a disable stopped
// (jog_stream_guard.hpp); HostGain (0x683) a PID gain. The emergency stop jumps the queue: it
// reaches the controller in the next cycle whatever is waiting. The control core takes one command
// per cycle; the rest wait here. The step command (one motor's held angle, hold_step.hpp): motor
// and step range-checked here, the rest by the core in the host stage (apply_step).
//
// Replies (0x6A0): command_id = the command frame's identifier, seq = its seq, result = 0 or a
// RefusalReason, detail = bits 0-7 the control core's Refusal code (mode_machine.hpp, stable;
// 0 when the frame was refused before reaching it), bits 8-15 the oldest latched FaultCode
// (fault_codes.hpp) when a fault is active, bits 16-23 the 1-based index of the offending signal
// in the command's message (0 = none).
//
// Range checks before the control core sees a command: exact frame length (else malformed),
// known command and frame values, finite numbers (a NaN float gain is malformed), jog rates
// within the jog limit, gains within GainLimits (node_config.hpp; kp at least the holding gain,
// in every mode). A HostGain read (host::gain_read_code, axis 0-2) is answered by the node with
// the value in force or the bound. HostMove.duration goes to the
// control core, which plans the move to take exactly that long or refuses (duration_too_short,
// reply result out of range) when the velocity and acceleration limits do not allow it.
//
// Table upload (run FILE): HostCommand table begin (arg = rows, 2..kTableRows), then per row
// HostTableTime and HostTablePose with the row index, in order, then HostCommand table finish
// (arg = rows). Begin and finish are answered; rows are not (they stream: the host paces them at
// one frame per period, the same budget as the status frames). The first problem of an upload (a
// lost or reordered frame: row_missing; a pose outside the workspace; time not increasing; too
// many rows) is kept and is the finish's answer; the table stays unusable until a finish
// succeeds. Table replies: detail bits 0-7 the TableStatus (trajectory_table.hpp), 8-15 the
// fault, 16-31 the 1-based row of the problem.
//
// Status (0x6A1-0x6A7, 0x6AE, 0x6AF): at most ONE controller->host frame per cycle. Slots rotate
// over six cycles: StatusMode, StatusPose, StatusTheta, StatusTorque, StatusTiming, and a sixth
// slot that takes StatusLink, StatusRefusals and StatusDrives in turn (each at 1000/18 = 55.6 Hz),
// and StatusHoming as a fourth once the home command ran (one axis at a time, homing_status.hpp); a
// pending reply takes the cycle's slot (the status message it displaces comes round again six
// slots later), and a newly latched fault makes the next free slot a StatusMode. A period that
// carries a heartbeat or an event-timer PDO (event_traffic.hpp) gets no host frame: the slot waits
// for the next period, at most kMaxYieldsInARow periods in a row. So every status message runs at
// 1000/6 = 166.7 Hz or less, and the host traffic adds at most one 8-byte frame per period, 135 bit
// times worst case (55 + 10 n, Davis et al. 2007) = 13.5 % at 1 Mbit/s and 1 ms: the cyclic
// worst case 56.5 % of the minimal CST layout becomes 70.0 % with host traffic (bus_load.hpp),
// and the other non-cyclic frames go into periods without a host frame.
#pragma once

#include <cstdint>

#include "firmware/app/event_traffic.hpp"
#include "firmware/app/fixed_queue.hpp"
#include "firmware/app/homing_status.hpp"
#include "firmware/app/host_frame_check.hpp"
#include "firmware/app/host_protocol.hpp"
#include "firmware/app/jog_stream_guard.hpp"
#include "firmware/app/node_config.hpp"
#include "firmware/app/real.hpp"
#include "firmware/control/controller_io.hpp"
#include "firmware/control/hold_step.hpp"
#include "firmware/control/trajectory_table.hpp"

namespace hip::app {

inline constexpr int kStatusSlots = 6;
inline constexpr int kSixthSlotMessages = 3;  // the messages that share the sixth slot

// The controller's HostCommand::id for a host frame: identifier offset and seq.
constexpr std::uint16_t command_tag(std::uint32_t can_id, std::uint8_t seq) noexcept {
  return static_cast<std::uint16_t>(((can_id - host::id::kCommand) & 0xFF) << 8 | seq);
}
constexpr std::uint32_t tag_can_id(std::uint16_t tag) noexcept {
  return host::id::kCommand + (tag >> 8);
}
constexpr std::uint8_t tag_seq(std::uint16_t tag) noexcept {
  return static_cast<std::uint8_t>(tag & 0xFF);
}

struct HostReply {
  std::uint32_t command_id = 0;
  std::uint8_t seq = 0;
  host::RefusalReason result = host::RefusalReason::kAccepted;
  std::uint32_t detail = 0;
};

struct JogSetpoint {
  bool fresh = false;  // arrived since the controller last took it (the keepalive)
  control::JogFrame frame = control::JogFrame::kPlatform;
  model::Vec3<Real> rates = model::Vec3<Real>::Zero();
};

struct TableOp {
  enum class Kind : std::uint8_t { kBegin, kTime, kPose, kFinish } kind = Kind::kBegin;
  std::uint16_t count = 0;  // begin/finish: rows; time/pose: the row index
  std::uint8_t seq = 0;
  Real t = 0;
  model::Vec3<Real> q = model::Vec3<Real>::Zero();
};

struct GainRequest {
  std::uint8_t axis = 0;  // 0..2, 255 = all
  host::Gain gain = host::Gain::kKp;
  bool read = false;  // answer with a value instead of setting it:
  host::GainReadOf read_of = host::GainReadOf::kInForce;
  Real value = 0;
  std::uint8_t seq = 0;
};

// What the status frames report, filled by the node after the control step.
struct StatusSnapshot {
  control::Mode mode = control::Mode::kBoot;
  control::FaultCode first_fault = control::FaultCode::kNone;
  std::uint8_t fault_axis = control::kAllAxes;
  std::uint8_t fault_count = 0;
  std::uint8_t drive_flags = 0;  // bits 0-2 enabled, 3-5 faulted
  bool planning =
      false;  // a commanded motion is being planned and checked (StatusMode flags bit 6)
  std::uint64_t cycle = 0;
  model::Vec3<Real> q = model::Vec3<Real>::Zero();  // the estimated orientation
  std::array<Real, 3> q_desired{};
  // rad, the angle between R(q_desired) and R(q) (orientation_error.hpp): worked out when asked
  // (the pose frame, a probe), not in every cycle, since two rotations and an atan2 are a
  // noticeable part of the MCU's cycle and most cycles send no pose frame.
  Real tracking_error() const noexcept;
  std::array<Real, 3> theta{}, torque{};
  Real progress = 0;      // s since the running motion started
  Real bus_load_pct = 0;  // computed, with host traffic (bus_load.hpp)
  Real compute_mean = 0, compute_max = 0, jitter_p99 = 0;  // s
  std::uint32_t deadline_misses = 0;
  // StatusDrives: per drive the state byte (host_protocol.hpp), recovery, nearest singularity.
  std::array<std::uint8_t, 3> drive_state{};
  control::FaultCode recovery = control::FaultCode::kNone;  // none: not recovering
  std::uint8_t singularity = 0;                             // control::SingularityType
  Real singularity_margin = 1;
  std::uint8_t unpowered_motion = 0;
  HomingStatus homing{};  // StatusHoming, in the spare slot once homing ran (homing_status.hpp)
};

// Physical -> Refusal mapping of the control core's reasons.
host::RefusalReason host_reason(control::Refusal r) noexcept;

struct HostServerCounters {
  std::uint64_t frames = 0, commands = 0, refused = 0, malformed = 0, replies_sent = 0;
  std::uint64_t status_sent = 0, send_failures = 0, jog_setpoints = 0;
  std::uint64_t periods_yielded = 0;  // periods left to other non-cyclic traffic
};

class HostServer {
 public:
  // The gate (host_frame_check.hpp) for one frame from the host range: false = refused and
  // counted (a repeat is answered with RefusalReason::kDuplicate); true = decode it.
  bool admit(const hal::CanFrame& f, control::FaultCode active_fault) noexcept;
  host::HostFrameGate& gate() noexcept { return gate_; }
  const host::HostFrameGate& gate() const noexcept { return gate_; }

  // Decodes one received host frame (host stage). `jog_running`: the controller is jogging, so a
  // jog frame is a setpoint rather than a start; `active_fault`: for the replies' detail.
  void decode(const hal::CanFrame& f, const NodeConfig& cfg, bool jog_running,
              control::FaultCode active_fault) noexcept;

  // For the controller, once per cycle before the step: the command to give it (e-stop first).
  bool take_command(control::HostCommand<Real>& out, bool& emergency_stop) noexcept;
  bool emergency_stop_pending() const noexcept { return estop_pending_; }
  // The homing method the last home command asked for (its arg; 0: the parameter file's).
  std::int16_t home_method() const noexcept { return home_method_; }
  JogSetpoint take_jog() noexcept;
  bool take_gain(GainRequest& out) noexcept { return gains_.pop(out); }

  // The table upload's frames, applied to the controller's table (Controller::table_begin/push/
  // finish/abort) in the host stage; answers begin and finish. The finish's spline is built
  // kTableBuildRowsPerCycle rows per call (trajectory_table.hpp), answered when it is built.
  static constexpr std::size_t kTableBuildRowsPerCycle = 64;
  template <typename Ctl>
  void apply_table_ops(Ctl& controller, control::FaultCode fault) noexcept;

  // A step command's step of the held pose (hold_step.hpp), applied in the host stage through
  // Controller::step_hold_to, which admits it or names why not; answered here.
  template <typename Ctl>
  void apply_step(Ctl& controller, control::FaultCode fault) noexcept;

  // Replies: from the control core (its CommandReply) or the node (gains).
  void reply(const control::CommandReply& r, control::FaultCode active_fault) noexcept;
  void reply(std::uint32_t can_id, std::uint8_t seq, host::RefusalReason why,
             std::uint32_t detail = 0) noexcept;
  void report_new_fault() noexcept { mode_due_ = true; }

  // The one frame to send this cycle (false: nothing). `period_busy`: the period carries other
  // non-cyclic traffic (EventTrafficForecast::busy), so the frame waits unless it has waited
  // kMaxYieldsInARow periods already.
  bool next_frame(const StatusSnapshot& s, hal::CanFrame& out, bool period_busy = false) noexcept;

  HostServerCounters& counters() noexcept { return counters_; }
  const HostServerCounters& counters() const noexcept { return counters_; }
  std::uint64_t replies_dropped() const noexcept { return replies_.dropped(); }
  bool replies_pending() const noexcept { return !replies_.empty(); }
  bool jog_start_pending() const noexcept { return jog_start_pending_; }
  JogStreamGuard& jog_guard() noexcept { return jog_guard_; }

 private:
  void refuse(const hal::CanFrame& f, std::uint8_t seq, host::RefusalReason why,
              std::uint32_t detail) noexcept;
  void decode_command(const hal::CanFrame& f, const NodeConfig& cfg,
                      control::FaultCode fault) noexcept;
  void decode_jog(const hal::CanFrame& f, const NodeConfig& cfg, bool jog_running,
                  control::FaultCode fault) noexcept;
  void decode_move(const hal::CanFrame& f, control::FaultCode fault) noexcept;
  void decode_gain(const hal::CanFrame& f, const NodeConfig& cfg,
                   control::FaultCode fault) noexcept;
  hal::CanFrame status_frame(int slot, const StatusSnapshot& s) const noexcept;

  FixedQueue<control::HostCommand<Real>, 8> commands_;
  FixedQueue<HostReply, 16> replies_;
  FixedQueue<GainRequest, 8> gains_;
  FixedQueue<TableOp, 32> table_ops_;  // the tap hands over at most 32 host frames per stage
  bool upload_open_ = false;
  std::uint16_t upload_rows_ = 0, upload_next_ = 0;
  bool upload_have_time_ = false;
  Real upload_t_ = 0;
  control::TableStatus upload_status_ = control::TableStatus::kOk;
  std::uint16_t upload_bad_row_ = 0;
  bool table_building_ = false;  // a finish waits for its build
  std::uint8_t table_build_seq_ = 0;
  void table_reply(std::uint8_t seq, control::TableStatus st, std::uint16_t row,
                   control::FaultCode f) noexcept;
  void decode_table(const hal::CanFrame& f) noexcept;
  host::HostFrameGate gate_;
  int sixth_turn_ = 0;  // the sixth slot: 0 StatusLink, 1 StatusRefusals, 2 StatusDrives
  std::uint16_t move_duration_ms_ = 0;  // the move duration command's value, for the next HostMove
  std::int16_t home_method_ = 0;  // the last accepted home command's method (0: the configured)
  struct StepRequest {
    bool pending = false;
    int motor = 1;
    Real amplitude = 0;  // rad, joint side
    std::uint8_t seq = 0;
  } step_{};
  bool estop_pending_ = false;
  std::uint16_t estop_tag_ = 0;
  bool jog_start_pending_ = false;
  JogSetpoint jog_{};
  JogStreamGuard jog_guard_{};
  bool mode_due_ = false;
  int slot_ = 0;
  int yields_in_a_row_ = 0;
  std::uint8_t homing_axis_ = 0;  // the axis of the next StatusHoming
  HostServerCounters counters_{};
};

template <typename Ctl>
void HostServer::apply_step(Ctl& c, control::FaultCode fault) noexcept {
  if (!step_.pending) return;
  step_.pending = false;
  const auto target = control::hold_step_target(c.desired().q, step_.motor, step_.amplitude);
  const control::Refusal why =
      target.refusal != control::Refusal::kNone ? target.refusal : c.step_hold_to(target.theta);
  if (why != control::Refusal::kNone) ++counters_.refused;
  reply(host::id::kCommand, step_.seq, host_reason(why),
        why == control::Refusal::kNone ? 0u
                                       : std::uint32_t{static_cast<std::uint8_t>(why)} |
                                             std::uint32_t{static_cast<std::uint8_t>(fault)} << 8);
}

template <typename Ctl>
void HostServer::apply_table_ops(Ctl& c, control::FaultCode fault) noexcept {
  using control::TableStatus;
  TableOp op;
  auto broken = [this](TableStatus st, std::uint16_t row) {
    if (upload_status_ != TableStatus::kOk) return;  // keep the first problem
    upload_status_ = st;
    upload_bad_row_ = row;
  };
  if (table_building_) {
    const control::TableLoadResult r = c.table_build(kTableBuildRowsPerCycle);
    table_building_ = c.table_building();
    if (!table_building_)
      table_reply(table_build_seq_, r.status, static_cast<std::uint16_t>(r.line), fault);
  }
  while (table_ops_.pop(op)) {
    switch (op.kind) {
      case TableOp::Kind::kBegin: {
        if (table_building_) table_reply(table_build_seq_, TableStatus::kBusy, 0, fault);
        table_building_ = false;  // the new upload drops the build
        const control::TableLoadResult r = c.table_begin();
        upload_open_ = r.status == TableStatus::kOk;
        upload_rows_ = op.count;
        upload_next_ = 0;
        upload_have_time_ = false;
        upload_status_ = TableStatus::kOk;
        upload_bad_row_ = 0;
        table_reply(op.seq, r.status, 0, fault);
        break;
      }
      case TableOp::Kind::kTime:
        if (!upload_open_) {
          gate_.count_stray_piece();
          break;
        }
        if (op.count != upload_next_ || upload_have_time_) {
          broken(TableStatus::kRowMissing, static_cast<std::uint16_t>(upload_next_ + 1));
          break;
        }
        upload_t_ = op.t;
        upload_have_time_ = true;
        break;
      case TableOp::Kind::kPose: {
        if (!upload_open_) {
          gate_.count_stray_piece();
          break;
        }
        if (op.count != upload_next_ || !upload_have_time_) {
          broken(TableStatus::kRowMissing, static_cast<std::uint16_t>(upload_next_ + 1));
          break;
        }
        upload_have_time_ = false;
        ++upload_next_;
        if (upload_status_ != TableStatus::kOk) break;
        if (upload_next_ > upload_rows_) {
          broken(TableStatus::kTooManyRows, upload_next_);
          break;
        }
        const control::TableLoadResult r = c.table_push(upload_t_, op.q);
        if (r.status != TableStatus::kOk) broken(r.status, upload_next_);
        break;
      }
      case TableOp::Kind::kFinish: {
        if (!upload_open_) {
          ++counters_.refused;
          reply(host::id::kCommand, op.seq, host::RefusalReason::kWrongMode,
                std::uint32_t{static_cast<std::uint8_t>(fault)} << 8);
          break;
        }
        upload_open_ = false;
        if (upload_status_ == TableStatus::kOk &&
            (upload_next_ != upload_rows_ || op.count != upload_rows_))
          broken(TableStatus::kRowMissing, static_cast<std::uint16_t>(upload_next_ + 1));
        if (upload_status_ != TableStatus::kOk) {
          c.table_abort();
          table_reply(op.seq, upload_status_, upload_bad_row_, fault);
          break;
        }
        const control::TableLoadResult r = c.table_finish_start();
        table_building_ = c.table_building();
        table_build_seq_ = op.seq;
        if (!table_building_)
          table_reply(op.seq, r.status, static_cast<std::uint16_t>(r.line), fault);
        break;
      }
    }
  }
}

}  // namespace hip::app
