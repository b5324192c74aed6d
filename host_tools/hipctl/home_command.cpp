// host_tools/hipctl/home_command.cpp: `hipctl home --bus BUS [--method NAME] [--timeout S]
// [--limit S] [--params FILE]`: runs the controller's homing (the host protocol's home command,
// whose arg carries the method; the sequence is firmware/app/homing_sequence.hpp) and follows it on
// the status frames until the controller leaves `homing`: enabled is success, then the offsets
// found are printed per axis from StatusHoming (firmware/app/homing_status.hpp), in counts and as
// the link angle they stand for (with the encoder resolution and gear ratios of --params, the
// paper's rig by default), with the time the sequence took. A homing fault (homing_timeout,
// homing_stop_not_found, homing_threshold_early, homing_drive_error) names the fault and the axis
// and exits 1, as does a refusal (a calibrated machine, a fault not reset) and a controller that
// stops answering for
// --timeout s (the wait every motion command uses, host_client.hpp).
#include <fmt/core.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include "firmware/app/host_protocol.hpp"
#include "firmware/control/fault_codes.hpp"
#include "firmware/control/mode_machine.hpp"
#include "firmware/port/linux/cli_checks.hpp"
#include "host_tools/hipctl/bus_arg.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/commands.hpp"
#include "host_tools/hipctl/host_client.hpp"
#include "host_tools/hipctl/model_io.hpp"

namespace hip::tools {

namespace {

namespace host = app::host;
constexpr double kTwoPi = 6.283185307179586;
constexpr unsigned kHomingDone = 2;  // StatusHoming state

// The methods a home command may name (app::kPlannedHomingMethods), by the EPOS4's numbers (6098)
// or these names.
struct MethodName {
  const char* name;
  int method;
  const char* what;
};
constexpr std::array kMethods = {
    MethodName{"stop-positive-index", -1, "current threshold on the positive stop, then the index"},
    MethodName{"stop-negative-index", -2, "current threshold on the negative stop, then the index"},
    MethodName{"stop-positive", -3, "current threshold on the positive stop"},
    MethodName{"stop-negative", -4, "current threshold on the negative stop"},
    MethodName{"actual-position", 37, "actual position: a fixture holds theta = 0"},
};

std::string method_list() {
  std::string s;
  for (const MethodName& m : kMethods)
    s += fmt::format("{}{} ({})", s.empty() ? "" : ", ", m.name, m.method);
  return s;
}

// NAME or the method's number; "" is the parameter file's (0 on the wire). Unknown: exit 2.
const MethodName* parse_method(const std::string& text) {
  if (text.empty()) return nullptr;
  for (const MethodName& m : kMethods)
    if (text == m.name || text == std::to_string(m.method)) return &m;
  throw BadInput(
      fmt::format("--method: '{}' is not a homing method here; one of {}", text, method_list()));
}

struct HomeArgs {
  std::string bus = kDefaultBus;
  std::string method;
  double timeout = 0.5;
  double limit = 300.0;
  std::string params;
};

bool in_mode(const ControllerStatus& s, control::Mode m) {
  return s.mode == static_cast<unsigned>(m);
}

void run_home(const HomeArgs& a) {
  const model::Parameters<double> p =
      load_parameters_or_default(a.params);           // bad file: exit 2 first
  const MethodName* method = parse_method(a.method);  // exit 2 first, too
  HostClient c(open_bus_or_throw(a.bus), a.bus, a.timeout);
  const auto t_start = std::chrono::steady_clock::now();
  const auto arg =
      static_cast<std::uint16_t>(static_cast<std::int16_t>(method ? method->method : 0));
  const HostReplyInfo r = c.command(host::Command::kHome, arg);
  if (!r.accepted()) throw Failure(fmt::format("home: {}", r.text()));
  if (method)
    fmt::print("home: accepted, method {} ({}: {})\n", method->method, method->name, method->what);
  else
    fmt::print("home: accepted, the controller's configured method\n");
  std::fflush(stdout);
  bool homing_seen = false, done = false;
  double elapsed = 0, last_print = 0;
  const double step = 0.05;
  while (!done && elapsed < a.limit) {
    c.watch(step, [&](unsigned bit) {
      const ControllerStatus& s = c.status();
      if (bit != 1) return true;
      if (in_mode(s, control::Mode::kHoming))
        homing_seen = true;
      else if (homing_seen || elapsed > 0.3)
        done = true;
      return !done;
    });
    elapsed += step;
    c.expect_answering("home", c.timeout());
    if (elapsed - last_print >= 1.0) {
      const ControllerStatus& s = c.status();
      fmt::print(
          "  {:5.1f} s  mode {}  theta {:7.3f} {:7.3f} {:7.3f} (uncalibrated counts as rad)\n",
          elapsed, s.mode_name(), s.theta[0], s.theta[1], s.theta[2]);
      std::fflush(stdout);
      last_print = elapsed;
    }
  }
  const ControllerStatus& s = c.status();
  if (!done)
    throw Failure(
        fmt::format("home: still homing after {:.0f} s (mode {})", a.limit, s.mode_name()));
  if (in_mode(s, control::Mode::kFault)) {
    throw Failure(fmt::format(
        "home: homing ended in fault {} on axis {}; the drives are disabled", s.fault_name(),
        s.fault_axis < 3 ? fmt::format("{}", s.fault_axis + 1) : std::string("(all)")));
  }
  if (!in_mode(s, control::Mode::kEnabled)) {
    throw Failure(
        fmt::format("home: the controller left homing for mode {}, not enabled", s.mode_name()));
  }
  // The outcome per axis: StatusHoming comes one axis at a time, a turn of the sixth status slot.
  c.status().homing_seen = 0;
  c.watch(std::max(1.0, 4 * c.timeout()), [&](unsigned) {
    const ControllerStatus& h = c.status();
    if (h.homing_seen != 7) return true;
    for (int i = 0; i < 3; ++i)
      if (h.homing_state[static_cast<std::size_t>(i)] != kHomingDone) return true;
    return false;
  });
  const ControllerStatus& h = c.status();
  if (h.homing_seen != 7)
    throw Failure(
        "home: the controller is enabled but sent no homing outcome (StatusHoming 0x6A7)");
  const double took =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  for (std::size_t i = 0; i < 3; ++i) {
    const double counts_per_rad = p.encoder.counts_per_turn * p.drive[i].gear_ratio / kTwoPi;
    // In the drive's counter after the homing re-zeroed it (30B1 at the reference), so it says
    // where theta = 0 lies in that counter, not where the joint powered up.
    fmt::print("axis {}: zero offset {} counts ({:.4f} rad at the link in the re-zeroed counter)\n",
               i + 1, h.zero_offset[i], h.zero_offset[i] / counts_per_rad);
  }
  fmt::print(
      "homed in {:.2f} s (the controller's sequence; {:.1f} s here): mode enabled, holding\n",
      h.homing_time[0], took);
}

}  // namespace

void add_home_command(CLI::App& app) {
  auto a = std::make_shared<HomeArgs>();
  auto* cmd = app.add_subcommand(
      "home", "run the controller's homing (incremental encoders) and print the offsets found");
  cmd->add_option("--bus", a->bus, kBusHelp)->capture_default_str();
  cmd->add_option("--method", a->method,
                  "homing method for this run, by name or EPOS4 number: " + method_list() +
                      " (default: the controller's [homing] method)");
  cmd->add_option("--timeout", a->timeout,
                  "seconds without a reply or status frame before the controller counts as gone")
      ->capture_default_str()
      ->check(port::timeout_seconds());
  cmd->add_option(
         "--limit", a->limit,
         "seconds the whole homing may take here (the controller's own timeouts are in [homing])")
      ->capture_default_str()
      ->check(port::timeout_seconds());
  cmd->add_option(
      "--params", a->params,
      "parameter file for the encoder resolution and gear ratios (default: the paper's rig)");
  cmd->footer(
      "Exit codes: 0 homed, 1 refused, a homing fault (named) or the controller stopped answering, "
      "2 bad input.");
  cmd->callback([a] { run_home(*a); });
}

}  // namespace hip::tools
