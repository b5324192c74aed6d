// host_tools/hipctl/capture_command.cpp: `hipctl capture --bus BUS --for S --out FILE.csv`: every
// control cycle of the next S seconds, recorded in the controller node and fetched afterwards
// (firmware/app/capture_service.hpp): desired and measured motor angles and rates and the
// commanded torques at 1 kHz, and the actual torque of the drive that is the torque probe
// (--torque-actual N remaps it first: pdo_layout.hpp), to a CSV with one row per cycle.
//
// Checks what it writes: every sample's seven parts arrived (a sample with a lost frame is fetched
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
#include "host_tools/hipctl/capture_client.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/commands.hpp"
#include "host_tools/hipctl/host_client.hpp"

namespace hip::tools {
namespace {

namespace host = app::host;

struct CaptureArgs {
  std::string bus = kDefaultBus, out;
  double for_s = 1.0;
  double timeout = 0.5;
  int torque_drive = -1;  // -1: leave the torque probe as it is
};

void write_csv(const CaptureArgs& a, const CaptureRecord& r) {
  std::ofstream out(a.out);
  out << "t,mode,deadline_miss";
  for (const char* n :
       {"theta_desired", "theta", "thetadot_desired", "thetadot", "torque", "torque_actual"})
    for (int k = 1; k <= 3; ++k) out << ',' << n << k;
  out << '\n';
  const double scale[5] = {host::kAngleScale, host::kAngleScale, host::kRateScale, host::kRateScale,
                           host::kTorqueScale};
  for (const app::CaptureSample& s : r.samples) {
    out << fmt::format("{:.6f},{},{}", 1e-6 * s.t_us, s.mode,
                       (s.flags & app::kCaptureDeadlineMiss) ? 1 : 0);
    for (std::size_t v = 0; v < 15; ++v) out << fmt::format(",{:.4f}", s.values[v] * scale[v / 3]);
    for (std::size_t v = 15; v < 18; ++v) {  // empty: that drive's torque was not measured
      if (s.values[v] == app::kCaptureNotMeasured)
        out << ',';
      else
        out << fmt::format(",{:.4f}", s.values[v] * host::kTorqueScale);
    }
    out << '\n';
  }
  if (!out.flush()) throw Failure(fmt::format("--out {}: write failed", a.out));
}

void run_capture(const CaptureArgs& a) {
  const std::string e = hal::check_output_path(a.out, "--out");
  if (!e.empty()) throw BadInput(e);
  const auto cycles = static_cast<std::size_t>(std::round(a.for_s * 1000.0));
  HostClient c(open_bus_or_throw(a.bus), a.bus, a.timeout);
  if (a.torque_drive >= 0) set_torque_probe(c, a.torque_drive);
  (void)arm_capture(c, cycles, a.for_s);
  const hal::Clock& clock = hal::monotonic_clock();
  const hal::Nanos t0 = clock.now();
  c.watch(a.for_s + 0.05, nullptr);
  c.expect_answering("capture", 1.0);

  const std::size_t n = wait_captured(c, cycles);
  if (n < cycles)
    throw Failure(fmt::format("capture: the controller recorded {} of {} cycles", n, cycles));
  const CaptureRecord r = fetch_capture(c, n);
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
                  "CSV file: t, mode, deadline_miss, desired/measured theta and rates, torque, "
                  "torque_actual (empty where not measured)")
      ->required();
  cmd->add_option("--for", a->for_s, "seconds to capture from now")
      ->capture_default_str()
      ->check(port::finite_in(0.001, 65.535, "seconds"));
  cmd->add_option("--torque-actual", a->torque_drive,
                  "drive (1-3) whose actual torque (6077) the capture records, 0 none; the drives "
                  "must be disabled for the remap (default: as it is)")
      ->check(CLI::Range(0, 3));
  cmd->add_option("--timeout", a->timeout, "seconds to wait for each answer")
      ->capture_default_str()
      ->check(port::finite_in(0.001, 60, "seconds"));
  cmd->footer(
      "Exit codes: 0 ok, 1 bus error, the controller not answering or samples missing, 2 bad "
      "input.");
  cmd->callback([a] { run_capture(*a); });
}

}  // namespace hip::tools
