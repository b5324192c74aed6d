// host_tools/hipctl/step_command.cpp: `hipctl step --bus BUS --axis 1|2|3 [--amplitude RAD]
// [--duration S] [--json] [--params FILE]`: one motor's step response over the bus, the bench form
// of `hip-sim --lockstep --step-response` (sim/runner/step_response.hpp) with the same figures
// from the same computation (firmware/control/step_metrics.hpp): rise time, overshoot, settling
// time, steady-state error, and the other motors' largest excursion.
//
// How: the full-rate capture (firmware/app/capture_service.hpp) is armed for kPreStepCycles plus
// the duration plus kLatencyCycles, then the step command (HostCommand 11,
// firmware/control/hold_step.hpp) steps the motor's held angle; the controller admits it only while
// enabled and holding, to a pose inside the workspace, and holds the new pose after it. Once the
// record is complete hipctl steps back by -A (so the joint ends where it started) and fetches the
// record. The step's cycle is the first sample whose desired angle left the held one by more than
// half the step; t counts from that cycle's start (the measured angle there is the one the step's
// first torque starts from), y is the measured angle (the encoder's, at the capture's 0.1 mrad)
// minus the held angle. The settling band's floor is one encoder count of --params's resolution or
// the capture's step, whichever is larger.
//
// Bad values (axis, amplitude, duration, --params) are refused before the bus is opened (exit 2);
// a step the controller refuses as outside the workspace or the limits is bad input too (exit 2);
// any other refusal, an incomplete record or a step not seen in it is a failure (exit 1).
#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "firmware/app/capture_service.hpp"
#include "firmware/app/host_protocol.hpp"
#include "firmware/control/hold_step.hpp"
#include "firmware/control/mode_machine.hpp"
#include "firmware/control/step_metrics.hpp"
#include "firmware/port/linux/cli_checks.hpp"
#include "host_tools/hipctl/bus_arg.hpp"
#include "host_tools/hipctl/capture_client.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/commands.hpp"
#include "host_tools/hipctl/host_client.hpp"
#include "host_tools/hipctl/model_io.hpp"

namespace hip::tools {
namespace {

namespace host = app::host;

// Cycles recorded before the step command is sent (the held angle before the step is in the
// record), and after the duration: the command's way to the controller (a reply's round trip on a
// loaded host) must not shorten the record after the step.
constexpr int kPreStepCycles = 100;
constexpr int kLatencyCycles = 150;
constexpr double kMaxDuration = 7.5;  // s: with the two above within hip-firmware's 8192 samples

struct StepArgs {
  std::string bus = kDefaultBus, params;
  int axis = 0;
  double amplitude = 0.02, duration = 1.0, timeout = 0.5;
  bool json = false;
};

struct StepFigures {
  control::StepMetrics m;
  double other_max_deviation = 0;  // rad
  std::size_t step_sample = 0, samples = 0;
};

// The figures of the captured record (see the header for t, y and the band).
StepFigures analyse(const std::vector<app::CaptureSample>& s, int axis, double amplitude,
                    std::size_t after, double min_band) {
  const std::size_t i = static_cast<std::size_t>(axis - 1);
  auto desired = [&](std::size_t k, std::size_t m) { return s[k].values[m] * host::kAngleScale; };
  auto measured = [&](std::size_t k, std::size_t m) {
    return s[k].values[3 + m] * host::kAngleScale;
  };
  std::size_t k0 = 0;
  while (k0 < s.size() && std::abs(desired(k0, i) - desired(0, i)) <= 0.5 * std::abs(amplitude))
    ++k0;
  if (k0 == 0 || k0 >= s.size())
    throw Failure(fmt::format(
        "step: the step of motor {} is not in the captured record ({} cycles): the desired angle "
        "never left the held one",
        axis, s.size()));
  if (s.size() - k0 < after)
    throw Failure(fmt::format(
        "step: the step came {} ms after the capture started: the record holds {} of the {} "
        "cycles after it",
        k0, s.size() - k0, after));
  StepFigures f;
  f.step_sample = k0;
  f.samples = after;
  std::vector<double> t, y;
  for (std::size_t k = k0; k < k0 + after; ++k) {
    t.push_back(1e-6 * static_cast<double>(s[k].t_us - s[k0].t_us));
    y.push_back(measured(k, i) - desired(k0 - 1, i));
    for (std::size_t m = 0; m < 3; ++m)
      if (m != i)
        f.other_max_deviation =
            std::max(f.other_max_deviation, std::abs(measured(k, m) - desired(k0 - 1, m)));
  }
  f.m = control::step_metrics(t, y, amplitude, min_band);
  return f;
}

void send_step(HostClient& c, int axis, std::int16_t counts, std::string_view what) {
  const HostReplyInfo r = c.command(host::Command::kStep, host::step_arg(axis, counts));
  if (r.accepted()) return;
  const std::string msg = fmt::format("{}: {}", what, r.text());
  using R = host::RefusalReason;
  if (r.result == R::kOutOfWorkspace || r.result == R::kNearSingularity ||
      r.result == R::kOutOfRange)
    throw BadInput(msg);
  throw Failure(msg);
}

void run_step(const StepArgs& a) {
  const model::Parameters<double> p = load_parameters_or_default(a.params);  // bad file: exit 2
  const auto counts = static_cast<std::int16_t>(std::lround(a.amplitude / host::kStepScale));
  if (counts == 0 || !(std::abs(a.amplitude) <= control::kMaxHoldStep))
    throw BadInput(fmt::format("--amplitude: {} rad is not within 0 < |A| <= {} rad",
                               port::shortest(a.amplitude), control::kMaxHoldStep));
  const double amplitude = counts * host::kStepScale;  // as the wire carries it
  const std::size_t i = static_cast<std::size_t>(a.axis - 1);
  const double count = 2 * M_PI / (p.encoder.counts_per_turn * p.drive[i].gear_ratio);
  const double min_band = std::max(count, host::kAngleScale);
  const auto after = static_cast<std::size_t>(std::lround(a.duration * 1000));
  const auto cycles = static_cast<std::uint16_t>(kPreStepCycles + after + kLatencyCycles);

  HostClient c(open_bus_or_throw(a.bus), a.bus, a.timeout);
  const HostReplyInfo arm =
      c.request(app::capture_control_frame(host::CaptureOp::kArm, 0, cycles), "capture arm");
  if (arm.result == host::RefusalReason::kOutOfRange)
    throw BadInput(fmt::format(
        "step: --duration {} s needs {} cycles of capture, more than the controller's {} cycles",
        port::shortest(a.duration), cycles, arm.detail >> 16));
  if (!arm.accepted()) throw Failure(fmt::format("step: capture arm: {}", arm.text()));
  c.watch(1e-3 * kPreStepCycles, nullptr);
  send_step(c, a.axis, counts, "step");
  c.watch(a.duration + 1e-3 * kLatencyCycles + 0.05, nullptr);  // the whole armed record
  c.expect_answering("step", 1.0);
  const std::size_t n = wait_captured(c, cycles);
  if (n < cycles)
    throw Failure(fmt::format("step: the controller recorded {} of {} cycles", n, cycles));
  send_step(c, a.axis, static_cast<std::int16_t>(-counts), "step back");
  const StepFigures f = analyse(fetch_capture(c, n).samples, a.axis, amplitude, after, min_band);
  const control::StepMetrics& m = f.m;
  if (a.json) {
    fmt::print(
        "{{\"motor\": {}, \"amplitude_rad\": {:.6g}, \"duration_s\": {:.6g}, \"rise_time_s\": "
        "{:.6g}, \"overshoot_pct\": {:.6g}, \"settling_time_s\": {:.6g}, \"settled\": {}, "
        "\"steady_state_error_rad\": {:.6g}, \"other_motors_max_deviation_rad\": {:.6g}, "
        "\"samples\": {}, \"settling_band_rad\": {:.6g}}}\n",
        a.axis, amplitude, 1e-3 * static_cast<double>(f.samples), m.rise_time_s, m.overshoot_pct,
        m.settling_time_s, m.settled ? "true" : "false", m.steady_state_error,
        f.other_max_deviation, f.samples, std::max(0.02 * std::abs(amplitude), min_band));
    return;
  }
  fmt::print(
      "step of motor {} by {:.4g} rad (bus): rise time (10-90 %) {:.1f} ms, overshoot {:.2f} %, "
      "settling {:.1f} ms ({}; band {:.2g} rad), steady-state error {:.3g} rad, other motors "
      "within "
      "{:.3g} rad; {} cycles from the step; stepped back\n",
      a.axis, amplitude, 1e3 * m.rise_time_s, m.overshoot_pct, 1e3 * m.settling_time_s,
      m.settled ? "settled" : "NOT settled", std::max(0.02 * std::abs(amplitude), min_band),
      m.steady_state_error, f.other_max_deviation, f.samples);
}

}  // namespace

void add_step_command(CLI::App& app) {
  auto a = std::make_shared<StepArgs>();
  auto* cmd = app.add_subcommand(
      "step", "one motor's step response over the bus: rise time, overshoot, settling");
  cmd->add_option("--bus", a->bus, kBusHelp)->capture_default_str();
  cmd->add_option("--axis", a->axis, "the motor to step (1, 2 or 3); the others hold")
      ->required()
      ->check(CLI::IsMember({1, 2, 3}));
  cmd->add_option("--amplitude", a->amplitude, "the step in rad, joint side (0 < |A| <= 0.2)")
      ->capture_default_str()
      ->check(port::finite_in(-control::kMaxHoldStep, control::kMaxHoldStep, "rad"));
  cmd->add_option("--duration", a->duration, "seconds recorded after the step")
      ->capture_default_str()
      ->check(port::finite_in(0.1, kMaxDuration, "seconds"));
  cmd->add_option("--params", a->params,
                  "parameter file: the encoder resolution and gear ratio (the settling band)");
  cmd->add_flag("--json", a->json, "print one JSON object");
  cmd->add_option("--timeout", a->timeout, "seconds to wait for each answer")
      ->capture_default_str()
      ->check(port::finite_in(0.001, 60, "seconds"));
  cmd->footer(
      "Needs the controller enabled and holding. Exit codes: 0 ok, 1 bus error, the controller "
      "refusing or not answering, the record incomplete; 2 bad input (also a step the controller "
      "refuses as outside the workspace or the limits).");
  cmd->callback([a] { run_step(*a); });
}

}  // namespace hip::tools
