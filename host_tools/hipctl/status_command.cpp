// host_tools/hipctl/status_command.cpp: `hipctl status [--watch]`: the controller's mode, first
// fault by name, each drive's state from its statusword and heartbeat, motor-space recovery and
// the nearest singularity, a fall while unpowered, pose q in degrees, motor angles, commanded
// torques, bus load and loop timing, from one round of the host protocol's status frames
// (controller_status.hpp).
// --watch redraws every 0.2 s until Ctrl-C.
#include <fmt/core.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <memory>
#include <string>

#include "firmware/port/linux/cli_checks.hpp"
#include "host_tools/hipctl/bus_arg.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/commands.hpp"
#include "host_tools/hipctl/host_client.hpp"

namespace hip::tools {

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_status_signal(int) { g_stop = true; }

constexpr double kDeg = 180.0 / M_PI;

std::string format_status(const ControllerStatus& s) {
  std::string out;
  out += fmt::format("mode      {}{}\n", s.mode_name(), s.planning() ? " (planning a motion)" : "");
  out += fmt::format("fault     {}", s.fault_code == 0 ? std::string("none") : s.fault_name());
  if (s.fault_code != 0) out += fmt::format(" (axis {}, {} active)", s.fault_axis, s.fault_count);
  out += "\n";
  for (int i = 0; i < 3; ++i) out += fmt::format("drive {}   {}\n", i + 1, s.drive_text(i));
  out += fmt::format("recovery  {}\n", s.recovery_text());
  out += fmt::format("nearest singularity  {}\n", s.singularity_text());
  for (int i = 0; i < 3; ++i)
    if ((s.unpowered_motion >> i) & 1u)
      out += fmt::format(
          "warning   motor {} moved faster than the speed limit while its drive was unpowered "
          "(the joint fell); cleared by the next enable\n",
          i + 1);
  out += fmt::format(
      "pose q    alpha {:8.3f}  beta {:8.3f}  gamma {:8.3f} deg   tracking error {:.3f} deg\n",
      s.q[0] * kDeg, s.q[1] * kDeg, s.q[2] * kDeg, s.tracking_error * kDeg);
  out += fmt::format("motors    theta1 {:8.3f}  theta2 {:8.3f}  theta3 {:8.3f} deg\n",
                     s.theta[0] * kDeg, s.theta[1] * kDeg, s.theta[2] * kDeg);
  out += fmt::format("torques   tau1 {:8.4f}  tau2 {:8.4f}  tau3 {:8.4f} N m\n", s.torque[0],
                     s.torque[1], s.torque[2]);
  out += fmt::format("bus load  {:.1f} %\n", s.bus_load);
  out += fmt::format(
      "timing    compute mean {:.1f} us, max {:.1f} us, jitter p99 {:.1f} us, deadline misses {}\n",
      s.compute_mean * 1e6, s.compute_max * 1e6, s.jitter_p99 * 1e6, s.deadline_misses);
  out += fmt::format("cycle     {}   trajectory time {:.3f} s\n", s.cycle, s.progress);
  out += fmt::format(
      "host link wire map {}, last seq {}; refused: bad check {}, repeated seq {}, wrong length "
      "{}, "
      "unknown id {}, remote {}, extended {}, stray upload pieces {}\n",
      s.wire_map_version, s.last_seq, s.bad_check, s.duplicate_seq, s.wrong_dlc, s.unknown_id,
      s.remote, s.extended, s.stray_pieces);
  return out;
}

void run_status(const std::string& spec, bool watch, double timeout) {
  if (timeout <= 0) throw BadInput("--timeout: must be positive");
  HostClient client(open_bus_or_throw(spec), spec, timeout);
  if (!watch) {
    fmt::print("{}", format_status(client.fresh_status()));
    return;
  }
  std::signal(SIGINT, on_status_signal);
  std::signal(SIGTERM, on_status_signal);
  while (!g_stop) {
    const std::string text = format_status(client.fresh_status());
    fmt::print("\x1b[H\x1b[2J{}(Ctrl-C to quit)\n", text);
    std::fflush(stdout);
    client.watch(0.2, [](unsigned) { return !g_stop; });
  }
}

}  // namespace

void add_status_command(CLI::App& app) {
  struct Args {
    std::string bus = kDefaultBus;
    bool watch = false;
    double timeout = 0.5;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand(
      "status", "controller mode, faults, pose, motor angles, torques, bus load, timing");
  cmd->add_option("--bus", a->bus, kBusHelp)->capture_default_str();
  cmd->add_flag("--watch", a->watch, "refresh until Ctrl-C");
  cmd->add_option("--timeout", a->timeout, "seconds to wait for the status frames")
      ->capture_default_str()
      ->check(port::timeout_seconds());
  cmd->footer("Exit codes: 0 ok, 1 no answer from the controller, 2 bad input (bus string).");
  cmd->callback([a] { run_status(a->bus, a->watch, a->timeout); });
}

}  // namespace hip::tools
