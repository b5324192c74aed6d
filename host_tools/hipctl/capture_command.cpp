// host_tools/hipctl/capture_command.cpp: `hipctl capture --bus BUS --for S --out FILE.csv`: every
// control cycle of the next S seconds, recorded in the controller node and fetched afterwards
// (firmware/app/capture_service.hpp): desired and measured motor angles and rates and the
// commanded torques at 1 kHz, to a CSV with one row per cycle.
//
// Checks what it writes: every sample's six parts arrived (a sample with a lost frame is fetched
// again from there, up to kFetchRounds times; what is still missing then is a failure naming the
// samples), and the cycle stamps rise (a stamp that does not is a failure). It reports the cycle
// intervals (a late cycle shows as a longer one; the node still records every cycle) and the
// cycles that missed their deadline. A --for beyond the controller's capacity is bad input naming
// the capacity.
#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "firmware/app/capture_service.hpp"
#include "firmware/port/linux/cli_checks.hpp"
#include "hal/linux/monotonic_clock.hpp"
#include "hal/linux/text_file.hpp"
#include "host_tools/hipctl/bus_arg.hpp"
#include "host_tools/hipctl/capture_fetch.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/commands.hpp"
#include "host_tools/hipctl/host_client.hpp"

namespace hip::tools {
namespace {

namespace host = app::host;

constexpr int kFetchRounds = 5;
// A fetch that sends nothing for this long has ended (or stalled: the next round asks again).
constexpr double kStreamSilenceS = 0.3;

struct CaptureArgs {
  std::string bus = kDefaultBus, out;
  double for_s = 1.0;
  double timeout = 0.5;
};

struct Received {
  std::vector<app::CaptureSample> samples;
  std::vector<std::uint8_t> parts;  // bit p: part p of the sample arrived
  std::size_t frames = 0;
};

std::int16_t s16(const hal::CanFrame& f, std::size_t at) {
  return static_cast<std::int16_t>(std::uint16_t{f.data[at]} | std::uint16_t{f.data[at + 1]} << 8);
}

void take(Received& r, const hal::CanFrame& f) {
  const std::size_t slot = std::size_t{f.data[0]} | std::size_t{f.data[1]} << 8;
  const std::size_t i = slot / 8, part = slot % 8;
  if (i >= r.samples.size() || part >= host::kCaptureParts) return;
  app::CaptureSample& s = r.samples[i];
  if (part < 5) {
    for (std::size_t k = 0; k < 3; ++k) s.values[3 * part + k] = s16(f, 2 + 2 * k);
  } else {
    s.t_us = static_cast<std::uint32_t>(static_cast<std::uint16_t>(s16(f, 2))) |
             static_cast<std::uint32_t>(static_cast<std::uint16_t>(s16(f, 4))) << 16;
    const auto w = static_cast<std::uint16_t>(s16(f, 6));
    s.mode = static_cast<std::uint8_t>(w);
    s.flags = static_cast<std::uint8_t>(w >> 8);
  }
  r.parts[i] |= static_cast<std::uint8_t>(1u << part);
  ++r.frames;
}

constexpr std::uint8_t kAllParts = (1u << host::kCaptureParts) - 1;

std::size_t first_incomplete(const Received& r) {
  for (std::size_t i = 0; i < r.parts.size(); ++i)
    if (r.parts[i] != kAllParts) return i;
  return r.parts.size();
}

// One fetch from sample `from`: receives until every sample from there is complete or the stream
// goes quiet.
void fetch_round(HostClient& c, Received& r, std::size_t from) {
  const HostReplyInfo rep = c.request(
      app::capture_control_frame(host::CaptureOp::kFetch, 0, static_cast<std::uint16_t>(from)),
      "capture fetch");
  if (!rep.accepted())
    throw Failure(fmt::format("capture fetch from sample {}: {}", from, rep.text()));
  const hal::Clock& clock = hal::monotonic_clock();
  hal::Nanos quiet_end = clock.now() + static_cast<hal::Nanos>(kStreamSilenceS * 1e9);
  while (first_incomplete(r) < r.samples.size()) {
    hal::CanFrame f;
    const hal::RecvResult rr = c.bus().receive(f, quiet_end);
    if (rr.status == hal::RecvStatus::kDown || rr.status == hal::RecvStatus::kIoError)
      throw Failure(fmt::format("bus '{}': receive failed", c.spec()));
    if (rr.status != hal::RecvStatus::kFrame) {
      if (clock.now() >= quiet_end) break;
      continue;
    }
    if (f.id != host::id::kCaptureData || f.len != 8 || f.extended) continue;
    take(r, f);
    quiet_end = clock.now() + static_cast<hal::Nanos>(kStreamSilenceS * 1e9);
  }
  (void)c.request(app::capture_control_frame(host::CaptureOp::kStop, 0, 0), "capture stop");
}

}  // namespace

CaptureFetch fetch_capture(HostClient& c, std::size_t n) {
  Received r;
  r.samples.resize(n);
  r.parts.assign(n, 0);
  int rounds = 0;
  for (; rounds < kFetchRounds && first_incomplete(r) < n; ++rounds)
    fetch_round(c, r, first_incomplete(r));
  std::size_t missing = 0;
  for (std::uint8_t p : r.parts) missing += p != kAllParts;
  if (missing > 0)
    throw Failure(
        fmt::format("capture: {} of {} samples incomplete after {} fetches (first: sample {})",
                    missing, n, rounds, first_incomplete(r)));
  return CaptureFetch{std::move(r.samples), r.frames, rounds};
}

namespace {

void write_csv(const CaptureArgs& a, const CaptureFetch& r) {
  std::ofstream out(a.out);
  out << "t,mode,deadline_miss";
  for (const char* n : {"theta_desired", "theta", "thetadot_desired", "thetadot", "torque"})
    for (int k = 1; k <= 3; ++k) out << ',' << n << k;
  out << '\n';
  const double scale[5] = {host::kAngleScale, host::kAngleScale, host::kRateScale, host::kRateScale,
                           host::kTorqueScale};
  for (const app::CaptureSample& s : r.samples) {
    out << fmt::format("{:.6f},{},{}", 1e-6 * s.t_us, s.mode,
                       (s.flags & app::kCaptureDeadlineMiss) ? 1 : 0);
    for (std::size_t v = 0; v < 15; ++v) out << fmt::format(",{:.4f}", s.values[v] * scale[v / 3]);
    out << '\n';
  }
  if (!out.flush()) throw Failure(fmt::format("--out {}: write failed", a.out));
}

void run_capture(const CaptureArgs& a) {
  const std::string e = hal::check_output_path(a.out, "--out");
  if (!e.empty()) throw BadInput(e);
  const double cycles_d = std::round(a.for_s * 1000.0);
  HostClient c(open_bus_or_throw(a.bus), a.bus, a.timeout);
  const auto cycles = static_cast<std::uint16_t>(std::min(cycles_d, 65535.0));
  const HostReplyInfo arm =
      c.request(app::capture_control_frame(host::CaptureOp::kArm, 0, cycles), "capture arm");
  const std::uint32_t capacity = arm.detail >> 16;
  if (arm.result == host::RefusalReason::kOutOfRange || cycles_d > 65535.0)
    throw BadInput(fmt::format(
        "capture: --for {} s is {} cycles, more than the controller's capacity of {} cycles",
        port::shortest(a.for_s), cycles_d, capacity));
  if (!arm.accepted()) throw Failure(fmt::format("capture arm: {}", arm.text()));
  const hal::Clock& clock = hal::monotonic_clock();
  const hal::Nanos t0 = clock.now();
  c.watch(a.for_s + 0.05, nullptr);
  c.expect_answering("capture", 1.0);

  const HostReplyInfo probe =
      c.request(app::capture_control_frame(host::CaptureOp::kStop, 0, 0), "capture status");
  const std::size_t n = probe.detail & 0xFFFFu;
  if (n < cycles)
    throw Failure(fmt::format("capture: the controller recorded {} of {} cycles", n, cycles));
  const CaptureFetch r = fetch_capture(c, n);
  const int rounds = r.rounds;
  const double fetch_s = 1e-9 * static_cast<double>(clock.now() - t0) - a.for_s;
  std::uint32_t dmin = ~0u, dmax = 0;
  std::size_t misses = 0;
  for (std::size_t i = 0; i < n; ++i) {
    misses += (r.samples[i].flags & app::kCaptureDeadlineMiss) != 0;
    if (i == 0) continue;
    if (r.samples[i].t_us <= r.samples[i - 1].t_us)
      throw Failure(fmt::format(
          "capture: cycle stamp of sample {} ({} us) does not rise from sample {} ({} us)", i,
          r.samples[i].t_us, i - 1, r.samples[i - 1].t_us));
    const std::uint32_t d = r.samples[i].t_us - r.samples[i - 1].t_us;
    dmin = std::min(dmin, d);
    dmax = std::max(dmax, d);
  }
  write_csv(a, r);
  fmt::print(
      "capture: {} cycles, no gaps (t 0 to {:.3f} s; cycle interval {:.3f}-{:.3f} ms; {} deadline "
      "misses); "
      "fetched {} frames in {:.1f} s ({} fetch{}); written to {}\n",
      n, 1e-6 * r.samples.back().t_us, n > 1 ? 1e-3 * dmin : 0.0, n > 1 ? 1e-3 * dmax : 0.0, misses,
      r.frames, fetch_s, rounds, rounds == 1 ? "" : "es", a.out);
}

}  // namespace

void add_capture_command(CLI::App& app) {
  auto a = std::make_shared<CaptureArgs>();
  auto* cmd = app.add_subcommand(
      "capture", "every control cycle for S s (1 kHz), recorded in the controller, to a CSV");
  cmd->add_option("--bus", a->bus, kBusHelp)->capture_default_str();
  cmd->add_option("--out", a->out,
                  "CSV file: t, mode, deadline_miss, desired/measured theta and rates, torque")
      ->required();
  cmd->add_option("--for", a->for_s, "seconds to capture from now")
      ->capture_default_str()
      ->check(port::finite_in(0.001, 65.535, "seconds"));
  cmd->add_option("--timeout", a->timeout, "seconds to wait for each answer")
      ->capture_default_str()
      ->check(port::finite_in(0.001, 60, "seconds"));
  cmd->footer(
      "Exit codes: 0 ok, 1 bus error, the controller not answering or samples missing, 2 bad "
      "input.");
  cmd->callback([a] { run_capture(*a); });
}

}  // namespace hip::tools
