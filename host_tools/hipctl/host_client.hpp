// host_tools/hipctl/host_client.hpp: hipctl's side of the controller's host protocol
// (firmware/app/host_protocol.hpp): send a command frame with a fresh seq and wait for the
// ControllerReply with the same command id and seq; collect status frames. Every wait has a
// deadline, so an unreachable controller gives "no answer from the controller on BUS within
// 0.5 s" (Failure, exit 1), never a hang; a controller that stops answering during a wait is
// named the same way (expect_answering). A refusal comes back as a value; the commands decide
// whether it is bad input (a pose out of the workspace: exit 2) or a failure (exit 1).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "firmware/app/host_protocol.hpp"
#include "hal/can.hpp"
#include "host_tools/hipctl/controller_status.hpp"

namespace hip::tools {

struct HostReplyInfo {
  app::host::RefusalReason result = app::host::RefusalReason::kAccepted;
  std::uint32_t detail = 0;
  bool accepted() const { return result == app::host::RefusalReason::kAccepted; }
  std::string text() const;  // "accepted" or "refused: <reason> (fault <name>)"
};

class HostClient {
 public:
  HostClient(std::unique_ptr<hal::CanBus> bus, std::string spec, double timeout_s = 0.5);

  // Sends `frame` (its seq field set here) and waits for the reply. Throws Failure on timeout.
  HostReplyInfo request(hal::CanFrame frame, std::string_view what);
  HostReplyInfo command(app::host::Command c, std::uint16_t arg = 0);
  // Sends without waiting (jog setpoints after the first). Sets the check byte
  // (host_frame_check.hpp) after the caller's fields and seq; before the first command, checks the
  // wire map version.
  void send(hal::CanFrame frame, std::string_view what = {});  // what: the command, for errors
  // Failure unless the controller reports this hipctl's wire map version (StatusLink), once.
  void check_wire_map(std::string_view what = {});

  // Receives for up to `seconds`, folding status frames into status(); `on_status(bit)` after
  // each status frame may return false to stop early. Returns true if stopped early.
  bool watch(double seconds, const std::function<bool(unsigned)>& on_status);
  // Waits until every status message has been seen once; Failure naming the bus on timeout.
  const ControllerStatus& fresh_status();
  // For the commands that wait on a running controller (move, run, jog, home): Failure
  // "WHAT: the controller on BUS stopped answering: no status frame for S s (last: mode M)"
  // once no status frame has arrived for `silence_s` (status frames come every ~10 ms while the
  // controller runs; host_protocol.hpp). Counted from the last one, or from construction.
  void expect_answering(std::string_view what, double silence_s) const;
  double silent_s() const;

  ControllerStatus& status() { return status_; }
  const std::string& spec() const { return spec_; }
  double timeout() const { return timeout_s_; }
  void set_timeout(double s) { timeout_s_ = s; }
  hal::CanBus& bus() { return *bus_; }  // frames outside the request/status pattern (params read)
  std::uint8_t next_seq() { return ++seq_; }

 private:
  HostReplyInfo request_once(hal::CanFrame frame, std::string_view what);
  std::unique_ptr<hal::CanBus> bus_;
  std::string spec_;
  double timeout_s_;
  std::uint8_t seq_;
  bool wire_map_checked_ = false;
  ControllerStatus status_;
  hal::Nanos last_status_;  // monotonic time of the last status frame (or of construction)
};

}  // namespace hip::tools
