// host_tools/hipctl/gains_command.cpp: `hipctl gains get [--axis N] [--toml]` and `hipctl gains set
// --axis N [--kp ..] [--ki ..] [--kd ..] [--derivative-cutoff HZ] [--feedforward on|off]`: the
// controller's PID gains per motor (N = 1-3, the drive's number; motor-shaft units) over the host
// protocol's HostGain message (host_protocol.hpp: a write, or a read of the value in force or of
// its bound, answered in ControllerReply's detail as float32).
//
// set: the ranges are the controller's (model/gain_bounds.hpp, from the rig's parameters: kp at
// least the holding gain, every gain at most the 50 Hz bandwidth's), read from it first, so that
// a value outside them is refused before anything is sent (one line naming the value and its
// range, exit 2: nothing half-done); then each value is sent, and every gain is read back and
// printed. The controller takes gains only while its drives are disabled (refused: exit 1). The
// gains last until the controller restarts; to keep them, put `hipctl gains get --toml`'s [gains]
// table into the rig's parameter file and `hipctl params upload` it (used from the next boot).
#include <fmt/core.h>

#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "firmware/app/host_protocol.hpp"
#include "firmware/model/gain_bounds.hpp"
#include "firmware/model/params_toml.hpp"
#include "firmware/port/linux/cli_checks.hpp"
#include "host_tools/hipctl/bus_arg.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/commands.hpp"
#include "host_tools/hipctl/host_client.hpp"

namespace hip::tools {

namespace {

namespace host = app::host;
using host::Gain;
using host::GainReadOf;

struct GainInfo {
  Gain gain;
  std::string_view option;  // the CLI option and the name printed
  std::string_view unit;
};
constexpr GainInfo kGains[] = {{Gain::kKp, "kp", "N m/rad"},
                               {Gain::kKi, "ki", "N m/(rad s)"},
                               {Gain::kKd, "kd", "N m s/rad"},
                               {Gain::kDerivativeCutoff, "derivative-cutoff", "Hz"}};

struct Args {
  std::string bus = kDefaultBus;
  double timeout = 0.5;
  int axis = 0;  // 0: all (get only)
  bool toml = false;
  std::optional<double> value[4];
  std::string feedforward;  // "", "on", "off"
};

float read_gain(HostClient& c, int axis, Gain g, GainReadOf what) {
  const HostReplyInfo r =
      c.request(host::gain_read_frame(static_cast<std::uint8_t>(axis - 1), g, what), "gains get");
  if (!r.accepted())
    throw Failure(fmt::format("gains: reading a gain of motor {}: {}", axis, r.text()));
  return std::bit_cast<float>(r.detail);
}

struct AxisValues {
  double v[4]{};
};

AxisValues read_axis(HostClient& c, int axis) {
  AxisValues a;
  for (int k = 0; k < 4; ++k) a.v[k] = read_gain(c, axis, kGains[k].gain, GainReadOf::kInForce);
  return a;
}

void print_gains(HostClient& c, const std::vector<int>& axes, bool toml) {
  std::vector<AxisValues> values;
  for (int a : axes) values.push_back(read_axis(c, a));
  const bool ff = read_gain(c, axes.front(), Gain::kFeedforward, GainReadOf::kInForce) != 0.0f;
  if (toml) {
    model::TunedGains<double> g;
    g.given = true;
    g.feedforward = ff;
    for (std::size_t i = 0; i < 3; ++i)
      g.axis[i] =
          model::AxisGains<double>{values[i].v[0], values[i].v[1], values[i].v[2], values[i].v[3]};
    fmt::print(
        "# the controller's gains in force (hipctl gains get --toml), for the rig's parameter "
        "file\n{}",
        model::gains_toml(g));
    return;
  }
  for (std::size_t n = 0; n < axes.size(); ++n) {
    std::string line = fmt::format("motor {}:", axes[n]);
    for (int k = 0; k < 4; ++k)
      line += fmt::format("{} {} {:.6g} {}", k ? "," : "", kGains[k].option, values[n].v[k],
                          kGains[k].unit);
    fmt::print("{}\n", line);
  }
  fmt::print("feedforward: {}\n", ff ? "on" : "off");
}

void run_get(const Args& a) {
  if (a.toml && a.axis != 0)
    throw BadInput("gains get: --toml prints every motor's gains: leave out --axis");
  HostClient c(open_bus_or_throw(a.bus), a.bus, a.timeout);
  std::vector<int> axes = a.axis ? std::vector<int>{a.axis} : std::vector<int>{1, 2, 3};
  print_gains(c, axes, a.toml);
}

void run_set(const Args& a) {
  bool any = !a.feedforward.empty();
  for (const auto& v : a.value) any = any || v.has_value();
  if (!any)
    throw BadInput(
        "gains set: give at least one of --kp, --ki, --kd, --derivative-cutoff, --feedforward");
  HostClient c(open_bus_or_throw(a.bus), a.bus, a.timeout);
  // Every value against the controller's ranges before anything is sent.
  for (int k = 0; k < 4; ++k) {
    if (!a.value[k]) continue;
    const double v = *a.value[k];
    const double lo = read_gain(c, a.axis, kGains[k].gain, GainReadOf::kLowerBound);
    const double hi = read_gain(c, a.axis, kGains[k].gain, GainReadOf::kUpperBound);
    // A float32 on the wire: compare what the controller will compare.
    const double sent = static_cast<double>(static_cast<float>(v));
    const bool kp = kGains[k].gain == Gain::kKp;
    if (sent < lo || sent > hi || (kp && !(sent > 0))) {
      std::string why = fmt::format(
          "gains set: --{} {:g} for motor {} is outside the controller's range {:.6g}..{:.6g} {}",
          kGains[k].option, v, a.axis, lo, hi, kGains[k].unit);
      if (kp && sent < hi)
        why += fmt::format(
            " (the lower bound is the holding gain: the P term alone must hold this rig's largest "
            "gravity torque on the motor within {:g} rad; a smaller kp lets the joint sag or drop)",
            model::kHoldErrorRad);
      else if (sent > hi)
        why += fmt::format(
            " (the upper bound is the gain of a {:g} Hz loop bandwidth, beyond which the 1 kHz "
            "loop has "
            "no phase margin left)",
            model::kMaxGainBandwidthHz);
      throw BadInput(why);
    }
  }
  auto send = [&](std::uint8_t axis, Gain g, float v, std::string_view what) {
    const HostReplyInfo r = c.request(host::gain_frame(axis, g, v), "gains set");
    if (r.accepted()) return;
    if (r.result == host::RefusalReason::kWrongMode)
      throw Failure(fmt::format(
          "gains set: {}: {}: the controller takes gains only while the drives are disabled "
          "(hipctl disable)",
          what, r.text()));
    throw Failure(fmt::format("gains set: {}: {}", what, r.text()));
  };
  for (int k = 0; k < 4; ++k) {
    if (a.value[k])
      send(static_cast<std::uint8_t>(a.axis - 1), kGains[k].gain, static_cast<float>(*a.value[k]),
           fmt::format("--{} {:g}", kGains[k].option, *a.value[k]));
  }
  if (!a.feedforward.empty())
    send(255, Gain::kFeedforward, a.feedforward == "on" ? 1.0f : 0.0f,
         "--feedforward " + a.feedforward);
  fmt::print("gains set: accepted; in force now:\n");
  print_gains(c, {a.axis}, false);
}

void common_options(CLI::App* cmd, const std::shared_ptr<Args>& a) {
  cmd->add_option("--bus", a->bus, kBusHelp)->capture_default_str();
  cmd->add_option("--timeout", a->timeout, "seconds to wait for each reply")
      ->capture_default_str()
      ->check(port::timeout_seconds());
}

}  // namespace

void add_gains_command(CLI::App& app) {
  auto* gains = app.add_subcommand("gains", "the controller's PID gains per motor: get, set");
  gains->require_subcommand(1);

  auto ga = std::make_shared<Args>();
  auto* get = gains->add_subcommand("get", "print the gains in force (motor-shaft units)");
  common_options(get, ga);
  get->add_option("--axis", ga->axis, "motor 1, 2 or 3 (default: all)")->check(CLI::Range(1, 3));
  get->add_flag("--toml", ga->toml,
                "print a [gains] table for the rig's parameter file (hipctl params upload)");
  get->footer("Exit codes: 0 ok, 1 no answer from the controller, 2 bad input.");
  get->callback([ga] { run_get(*ga); });

  auto sa = std::make_shared<Args>();
  auto* set = gains->add_subcommand("set", "set gains of one motor (drives disabled), read back");
  common_options(set, sa);
  set->add_option("--axis", sa->axis, "motor 1, 2 or 3")->required()->check(CLI::Range(1, 3));
  for (int k = 0; k < 4; ++k) {
    set->add_option(fmt::format("--{}", kGains[k].option), sa->value[k],
                    fmt::format("{} ({})", kGains[k].option, kGains[k].unit))
        ->check(port::finite_in(-1e9, 1e9));
  }
  set->add_option("--feedforward", sa->feedforward,
                  "computed-torque feedforward (all motors): on or off")
      ->check(CLI::IsMember({"on", "off"}));
  set->footer(
      "Exit codes: 0 accepted, 1 refused by the controller (drives enabled) or no answer, 2 bad "
      "input (a value "
      "outside the controller's range, named with the range).");
  set->callback([sa] { run_set(*sa); });
}

}  // namespace hip::tools
