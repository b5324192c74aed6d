// host_tools/hipctl/host_client.cpp: see host_client.hpp.
#include "host_tools/hipctl/host_client.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <chrono>

#include "firmware/app/host_frame_check.hpp"
#include "firmware/control/fault_codes.hpp"
#include "hal/linux/monotonic_clock.hpp"
#include "host_tools/hipctl/cli_error.hpp"

namespace hip::tools {

namespace host = app::host;

std::string HostReplyInfo::text() const {
  if (accepted()) return "accepted";
  std::string s = fmt::format("refused: {}", host::refusal_name(result));
  const unsigned fault = (detail >> 8) & 0xFF;
  if (fault != 0 && fault < control::kFaultCodeCount) {
    s += fmt::format(" (active fault: {})",
                     control::fault_name(static_cast<control::FaultCode>(fault)));
  }
  return s;
}

HostClient::HostClient(std::unique_ptr<hal::CanBus> bus, std::string spec, double timeout_s)
    : bus_(std::move(bus)),
      spec_(std::move(spec)),
      timeout_s_(timeout_s),
      // A seq that differs between runs, so a late reply to an earlier hipctl is not taken for
      // ours.
      seq_(static_cast<std::uint8_t>(std::chrono::steady_clock::now().time_since_epoch().count() >>
                                     10)),
      last_status_(hal::monotonic_clock().now()) {}

double HostClient::silent_s() const {
  return 1e-9 * static_cast<double>(hal::monotonic_clock().now() - last_status_);
}

void HostClient::expect_answering(std::string_view what, double silence_s) const {
  const double s = silent_s();
  if (s < silence_s) return;
  throw Failure(
      fmt::format("{}: the controller on {} stopped answering: no status frame for {:.1f} s (last "
                  "seen: mode {})",
                  what, spec_, s, status_.seen ? status_.mode_name() : std::string("none")));
}

void HostClient::check_wire_map(std::string_view what) {
  if (wire_map_checked_) return;
  if (!(status_.seen & ControllerStatus::kLink)) {
    watch(timeout_s_, [this](unsigned bit) { return bit != ControllerStatus::kLink; });
  }
  if (!(status_.seen & ControllerStatus::kLink)) {
    if (status_.seen != 0) {
      throw Failure(fmt::format(
          "the controller on {} sends no StatusLink: it speaks an older host protocol "
          "(wire map 1) than this hipctl (wire map {}); use the hipctl built with its firmware",
          spec_, host::kWireMapVersion));
    }
    throw Failure(fmt::format("{}{}no answer from the controller on {} within {} s", what,
                              what.empty() ? "" : ": ", spec_, timeout_s_));
  }
  if (status_.wire_map_version != host::kWireMapVersion) {
    throw Failure(fmt::format(
        "the controller on {} speaks host protocol wire map {}, this hipctl wire map {}; "
        "use the hipctl built with its firmware",
        spec_, status_.wire_map_version, host::kWireMapVersion));
  }
  wire_map_checked_ = true;
}

void HostClient::send(hal::CanFrame frame, std::string_view what) {
  check_wire_map(what);
  host::seal(frame);
  const hal::SendStatus s = bus_->send(frame);
  if (s != hal::SendStatus::kOk) throw Failure(fmt::format("bus '{}': send failed", spec_));
}

// A fresh hipctl starts its seq from the clock, so its first frame can carry by chance the seq of
// the last frame an earlier hipctl sent on that identifier: the controller's gate then refuses it
// as a repeat (RefusalReason::kDuplicate) without acting on it. That refusal of a frame this
// process never sent before is a collision, not a repeat, so the request goes out once more with
// the next seq.
HostReplyInfo HostClient::request(hal::CanFrame frame, std::string_view what) {
  const HostReplyInfo first = request_once(frame, what);
  if (first.result != host::RefusalReason::kDuplicate) return first;
  return request_once(frame, what);
}

HostReplyInfo HostClient::request_once(hal::CanFrame frame, std::string_view what) {
  const host::Message* m = host::find_message(frame.id);
  const host::Signal* seq_sig = m ? host::find_signal(*m, "seq") : nullptr;
  const std::uint8_t seq = next_seq();
  if (seq_sig) host::write_raw(frame, *seq_sig, seq);
  send(frame, what);
  const hal::Clock& clock = hal::monotonic_clock();
  const hal::Nanos end = clock.now() + static_cast<hal::Nanos>(timeout_s_ * 1e9);
  const host::Message& reply = *host::find_message(host::id::kReply);
  while (true) {
    const hal::Nanos now = clock.now();
    if (now >= end) break;
    hal::CanFrame f;
    const hal::RecvResult r = bus_->receive(f, end);
    if (r.status == hal::RecvStatus::kDown || r.status == hal::RecvStatus::kIoError) {
      throw Failure(fmt::format("bus '{}': receive failed", spec_));
    }
    if (r.status != hal::RecvStatus::kFrame) continue;
    if (status_.apply(f) != 0) last_status_ = clock.now();
    if (f.id != host::id::kReply || f.len != reply.length || f.extended) continue;
    const auto cid = host::read_raw(f, host::signal(host::id::kReply, "command_id"));
    const auto rseq = host::read_raw(f, host::signal(host::id::kReply, "seq"));
    if (cid != frame.id || rseq != seq) continue;
    HostReplyInfo out;
    out.result = static_cast<host::RefusalReason>(
        host::read_raw(f, host::signal(host::id::kReply, "result")));
    out.detail = host::read_raw(f, host::signal(host::id::kReply, "detail"));
    return out;
  }
  throw Failure(
      fmt::format("{}: no answer from the controller on {} within {} s", what, spec_, timeout_s_));
}

HostReplyInfo HostClient::command(host::Command c, std::uint16_t arg) {
  return request(host::command_frame(c, 0, arg), command_name(c));
}

bool HostClient::watch(double seconds, const std::function<bool(unsigned)>& on_status) {
  const hal::Clock& clock = hal::monotonic_clock();
  const hal::Nanos end = clock.now() + static_cast<hal::Nanos>(seconds * 1e9);
  while (true) {
    const hal::Nanos now = clock.now();
    if (now >= end) return false;
    hal::CanFrame f;
    const hal::RecvResult r = bus_->receive(f, std::min(end, now + 50'000'000));
    if (r.status == hal::RecvStatus::kDown || r.status == hal::RecvStatus::kIoError) {
      throw Failure(fmt::format("bus '{}': receive failed", spec_));
    }
    if (r.status != hal::RecvStatus::kFrame) {
      if (on_status && !on_status(0)) return true;
      continue;
    }
    const unsigned bit = status_.apply(f);
    if (bit != 0) last_status_ = clock.now();
    if (bit && on_status && !on_status(bit)) return true;
  }
}

const ControllerStatus& HostClient::fresh_status() {
  status_.seen = 0;
  // Only kAll's bits make a complete status: StatusHoming (bit 256) comes only once the home
  // command ran, and its arrival must not keep the set from ever being complete.
  const auto complete = [this] {
    return (status_.seen & ControllerStatus::kAll) == ControllerStatus::kAll;
  };
  const bool all = watch(timeout_s_, [&](unsigned) { return !complete(); });
  if (!all && status_.seen != 0) check_wire_map();  // an older controller: say so
  if (!all)
    throw Failure(
        fmt::format("status: no answer from the controller on {} within {} s", spec_, timeout_s_));
  check_wire_map();
  return status_;
}

}  // namespace hip::tools
