// host_tools/hipctl/jog_command.cpp: `hipctl jog --motor N --velocity V --for S` and `hipctl jog
// --axis alpha|beta|gamma --velocity V --for S`: streams HostJog setpoints at 50 Hz (the stream is
// the controller's keepalive: its jog ramps to rest 0.2 s after the last frame,
// firmware/control/trajectory_jog.hpp), then zero rates, then HostCommand hold so the controller
// ends the jog cleanly instead of latching host_keepalive_lost. Prints where the joint started
// and ended. The first setpoint is answered (it starts the jog); a refusal exits 1, and so does a
// controller that stops sending status frames for --timeout while the stream runs. The stream
// watches the controller's mode: when the jog stops without this client (an e-stop, a fault or a
// disable, from any client: mode fault or ready) the stream ends and says so, exit 1 (the
// controller does not let this stream start the joint again: jog_stream_guard.hpp); when the
// controller ends it itself (mode enabled: recovery over) the stream ends and says that. Without
// --motor and --axis, on a terminal: the interactive UI (jog_tui.cpp).
#include <fmt/core.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <thread>

#include "firmware/app/host_command_map.hpp"
#include "firmware/app/host_protocol.hpp"
#include "firmware/control/mode_machine.hpp"
#include "firmware/port/linux/cli_checks.hpp"
#include "host_tools/hipctl/bus_arg.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/commands.hpp"
#include "host_tools/hipctl/host_client.hpp"
#include "host_tools/hipctl/jog_tui.hpp"

namespace hip::tools {

namespace {

namespace host = app::host;
constexpr double kDeg = 180.0 / M_PI;
constexpr double kStreamPeriod = 0.02;  // 50 Hz: ten frames per keepalive timeout

hal::CanFrame jog_frame(bool axis, int index, double rate) {
  hal::CanFrame f =
      host::make_frame(*host::find_message(axis ? host::id::kJogAxis : host::id::kJog));
  for (int i = 0; i < 3; ++i) host::write_physical(f, *host::kJogRates[i], i == index ? rate : 0.0);
  return f;
}

void run_jog(const std::string& spec, int motor, const std::string& axis, double velocity,
             double for_s, double timeout) {
  const bool by_axis = !axis.empty();
  if (!std::isfinite(velocity))
    throw BadInput("jog: --velocity is required with --motor or --axis");
  if (by_axis == (motor != 0))
    throw BadInput("jog: give either --motor 1|2|3 or --axis alpha|beta|gamma");
  int index = motor - 1;
  if (by_axis) {
    index = axis == "alpha" ? 0 : axis == "beta" ? 1 : axis == "gamma" ? 2 : -1;
    if (index < 0) throw BadInput(fmt::format("--axis '{}': expected alpha, beta or gamma", axis));
  } else if (motor < 1 || motor > 3) {
    throw BadInput(fmt::format("--motor {}: expected 1, 2 or 3", motor));
  }
  const host::Signal& rs = *host::kJogRates[0];
  if (!(std::abs(velocity) <= rs.max))
    throw BadInput(fmt::format("--velocity {}: outside {}..{} rad/s", velocity, rs.min, rs.max));
  if (!(for_s > 0 && for_s <= 600))
    throw BadInput(fmt::format("--for {}: expected 0 < S <= 600", for_s));

  HostClient c(open_bus_or_throw(spec), spec, timeout);
  const ControllerStatus before = c.fresh_status();
  hal::CanFrame f = jog_frame(by_axis, index, velocity);
  const host::Signal& seq = host::signal(host::id::kJog, "seq");
  const HostReplyInfo r = c.request(f, "jog");
  if (!r.accepted()) throw Failure(fmt::format("jog: {}", r.text()));
  const auto t0 = std::chrono::steady_clock::now();
  auto next = t0;
  // Every StatusMode from here on was sent after the reply: the jog runs while it says moving.
  bool ended = false;
  const auto still_moving = [&](unsigned bit) {
    if (bit == 1 && c.status().mode != static_cast<unsigned>(control::Mode::kMoving)) ended = true;
    return !ended;
  };
  while (!ended && std::chrono::steady_clock::now() - t0 < std::chrono::duration<double>(for_s)) {
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(kStreamPeriod));
    host::write_raw(f, seq, c.next_seq());
    c.send(f);
    const double left =
        std::chrono::duration<double>(next - std::chrono::steady_clock::now()).count();
    if (left > 0) c.watch(left, still_moving);
    c.expect_answering("jog", c.timeout());
  }
  if (ended) {
    const double at = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const ControllerStatus& s = c.status();
    if (s.mode != static_cast<unsigned>(control::Mode::kEnabled))
      throw Failure(fmt::format(
          "jog: stopped by the controller after {:.2f} s: mode {}{}; this jog does not resume "
          "(start a new one)",
          at, s.mode_name(), s.fault_code ? " (" + s.fault_name() + ")" : std::string()));
    const ControllerStatus after = c.fresh_status();
    fmt::print("jog {} {}: ended by the controller after {:.2f} s (mode {}, recovery {})\n",
               by_axis ? "axis" : "motor", by_axis ? axis : std::to_string(motor), at,
               after.mode_name(), after.recovering() ? "on" : "over");
    return;
  }
  hal::CanFrame stop = jog_frame(by_axis, index, 0.0);
  for (int i = 0; i < 5; ++i) {
    host::write_raw(stop, seq, c.next_seq());
    c.send(stop);
    c.watch(kStreamPeriod, nullptr);
  }
  const HostReplyInfo h = c.command(host::Command::kHold);
  if (!h.accepted()) throw Failure(fmt::format("jog: hold at the end: {}", h.text()));
  const ControllerStatus after = c.fresh_status();
  const double a0 = by_axis ? before.q[index] : before.theta[index];
  const double a1 = by_axis ? after.q[index] : after.theta[index];
  fmt::print(
      "jog {} {} at {:+.3f} rad/s for {:.2f} s: {:.3f} -> {:.3f} deg (moved {:+.3f} deg), mode "
      "{}\n",
      by_axis ? "axis" : "motor", by_axis ? axis : std::to_string(motor), velocity, for_s,
      a0 * kDeg, a1 * kDeg, (a1 - a0) * kDeg, after.mode_name());
}

}  // namespace

void add_jog_command(CLI::App& app) {
  struct Args {
    std::string bus = kDefaultBus;
    int motor = 0;
    std::string axis;
    double velocity = NAN;
    double for_s = 1.0;
    double timeout = 0.5;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand(
      "jog", "jog one motor or one platform axis at a rate for a time (HostJog stream)");
  cmd->add_option("--bus", a->bus, kBusHelp)->capture_default_str();
  cmd->add_option("--motor", a->motor, "motor 1, 2 or 3 (theta rate)");
  cmd->add_option("--axis", a->axis, "platform axis alpha, beta or gamma (q rate)");
  cmd->add_option("--velocity", a->velocity,
                  "rad/s (with --motor/--axis; the interactive UI's start speed)")
      ->check(port::finite_in(-100, 100));
  cmd->add_option("--for", a->for_s, "seconds")
      ->capture_default_str()
      ->check(port::finite_in(0, 1e7));
  cmd->add_option("--timeout", a->timeout, "seconds to wait for the controller's reply")
      ->capture_default_str()
      ->check(port::timeout_seconds());
  cmd->footer(
      "Without --motor/--axis on a terminal: the interactive UI. Keys: q/a w/s e/d = motor 1/2/3 "
      "(or axis alpha/beta/gamma) +/-, m = per motor <-> per axis, + - = speed step, space = stop, "
      "E/D/R = enable/disable/reset, x or Ctrl-C = quit. A key counts as held while it repeats; "
      "releasing it stops the joint (the jog stream is the controller's keepalive).\n"
      "Exit codes: 0 ok, 1 refused or no answer from the controller, 2 bad input.");
  cmd->callback([a] {
    if (a->motor == 0 && a->axis.empty()) {
      if (!::isatty(STDIN_FILENO) || !::isatty(STDOUT_FILENO))
        throw BadInput(
            "jog: give --motor N or --axis NAME with --velocity (the interactive UI needs a "
            "terminal)");
      JogTuiOptions o;
      o.bus = a->bus;
      o.timeout = a->timeout;
      if (std::isfinite(a->velocity) && a->velocity > 0) o.speed = a->velocity;
      run_jog_tui(o);
      return;
    }
    run_jog(a->bus, a->motor, a->axis, a->velocity, a->for_s, a->timeout);
  });
}

}  // namespace hip::tools
