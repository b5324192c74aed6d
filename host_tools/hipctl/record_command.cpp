// host_tools/hipctl/record_command.cpp: `hipctl record --bus BUS --out DIR [--for S]`: the raw
// bus to DIR/bus.log in candump log format ("(SECONDS.MICROS) IFACE ID#DATA", what `candump -L`
// writes: canplayer, can-utils' log2asc and python-can's CanutilsLogReader read it; the stamps
// never decrease, log_stamps.hpp) and the controller's telemetry,
// decoded from the host protocol's status frames (controller_status.hpp), to DIR/telemetry.csv:
// one row per StatusPose frame, the other messages sample-and-hold. Motor speeds are the finite
// differences of consecutive StatusTheta frames (the protocol carries angles, not rates).
// A controller that has sent status frames and then stops for --timeout seconds ends the
// recording with what was recorded up to then and exit 1, naming when it went silent (a bus with
// no controller on it is recorded as it is). Both files stream to disk in whole lines, flushed at
// least every 50 ms, so a recording that is killed keeps all but its last 100 ms; no length
// limit.
#include <fmt/core.h>
#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iterator>
#include <memory>
#include <string>
#include <tuple>

#include "firmware/port/linux/cli_checks.hpp"
#include "hal/can_text.hpp"
#include "hal/linux/line_log.hpp"
#include "hal/linux/monotonic_clock.hpp"
#include "host_tools/hipctl/bus_arg.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/commands.hpp"
#include "host_tools/hipctl/controller_status.hpp"
#include "host_tools/hipctl/log_stamps.hpp"

namespace hip::tools {

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_record_signal(int) { g_stop = true; }

constexpr const char* kHeader =
    "t,mode,fault_code,alpha,beta,gamma,tracking_error,theta1,theta2,theta3,"
    "dtheta1,dtheta2,dtheta3,torque1,torque2,torque3,bus_load,progress";

void run_record(const std::string& spec, const std::string& dir, double for_s, double silence_s) {
  if (for_s < 0) throw BadInput(fmt::format("--for {}: must be at least 0", for_s));
  if (dir.empty()) throw BadInput("--out: a directory is needed");
  // The files first (a bad --out is refused before the bus is opened), streamed as they are made
  // (hal/linux/line_log.hpp): a killed recording is complete up to its last 100 ms.
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw BadInput(fmt::format("--out {}: cannot create: {}", dir, ec.message()));
  hal::LineLog log, csv;
  for (auto [file, path, what] : {std::tuple{&log, dir + "/bus.log", "bus log"},
                                  std::tuple{&csv, dir + "/telemetry.csv", "telemetry CSV"}}) {
    if (const std::string e = file->open(path, what); !e.empty()) throw BadInput("--out: " + e);
  }
  csv.line(kHeader, hal::monotonic_clock().now());
  auto bus = open_bus_or_throw(spec);
  std::signal(SIGINT, on_record_signal);
  std::signal(SIGTERM, on_record_signal);

  const std::string channel(hal::log_channel_name(spec));
  const hal::Clock& clock = hal::monotonic_clock();
  const hal::Nanos start = clock.now();
  const hal::Nanos end = for_s > 0 ? start + static_cast<hal::Nanos>(for_s * 1e9) : INT64_MAX;
  LogStamps stamps;
  ControllerStatus st;
  std::array<double, 3> dtheta{};
  std::array<double, 3> last_theta{};
  hal::Nanos last_theta_t = 0;
  hal::Nanos last_status = 0;  // 0: no status frame yet
  bool went_silent = false;
  long frames = 0, rows = 0;
  while (!g_stop) {
    const hal::Nanos now = clock.now();
    if (now >= end) break;
    if (silence_s > 0 && last_status != 0 &&
        now - last_status > static_cast<hal::Nanos>(silence_s * 1e9)) {
      went_silent = true;
      break;
    }
    hal::CanFrame f;
    log.flush_if_due(now);
    csv.flush_if_due(now);
    const hal::RecvResult r = bus->receive(f, std::min(end, now + hal::LineLog::kFlushIntervalNs));
    if (r.status == hal::RecvStatus::kDown || r.status == hal::RecvStatus::kIoError) {
      throw Failure(fmt::format("bus '{}': receive failed", spec));
    }
    if (r.status != hal::RecvStatus::kFrame) continue;
    log.line(hal::format_candump_log(f, stamps.wall(f, clock.now()), channel), clock.now());
    const hal::Nanos t = stamps.last_monotonic();
    ++frames;
    const unsigned bit = st.apply(f);
    if (bit != 0) last_status = t;
    if (bit == 4) {
      if (last_theta_t != 0 && t > last_theta_t) {
        for (int i = 0; i < 3; ++i)
          dtheta[i] =
              (st.theta[i] - last_theta[i]) / (1e-9 * static_cast<double>(t - last_theta_t));
      }
      last_theta = st.theta;
      last_theta_t = t;
    }
    if (bit == 2) {
      fmt::format_to(
          std::back_inserter(csv.begin_line()),
          "{:.6f},{},{},{:.5f},{:.5f},{:.5f},{:.6f},{:.5f},{:.5f},{:.5f},{:.4f},{:.4f},{:.4f},"
          "{:.5f},{:.5f},{:.5f},{:.1f},{:.3f}",
          1e-9 * static_cast<double>(t - start), st.mode, st.fault_code, st.q[0], st.q[1], st.q[2],
          st.tracking_error, st.theta[0], st.theta[1], st.theta[2], dtheta[0], dtheta[1], dtheta[2],
          st.torque[0], st.torque[1], st.torque[2], st.bus_load, st.progress);
      csv.end_line(clock.now());
      ++rows;
    }
  }
  for (hal::LineLog* file : {&log, &csv})
    if (const std::string e = file->close(); !e.empty()) throw Failure("--out: " + e);
  fmt::print("recorded {} frames to {}/bus.log, {} telemetry rows to {}/telemetry.csv", frames, dir,
             rows, dir);
  if (stamps.clamped() > 0) {
    fmt::print(" ({} frames out of stamp order, by up to {:.1f} us: stamped as the frame before)",
               stamps.clamped(), 1e-3 * static_cast<double>(stamps.max_clamp()));
  }
  fmt::print("\n");
  if (went_silent) {
    throw Failure(fmt::format(
        "record: the controller on {} stopped answering: no status frame for {:.1f} s after "
        "t = {:.3f} s (recorded up to there)",
        spec, silence_s, 1e-9 * static_cast<double>(last_status - start)));
  }
}

}  // namespace

void add_record_command(CLI::App& app) {
  struct Args {
    std::string bus = kDefaultBus;
    std::string out;
    double for_s = 0;
    double timeout = 1.0;
  };
  auto a = std::make_shared<Args>();
  auto* cmd =
      app.add_subcommand("record", "record the bus (candump log) and the telemetry (CSV) into DIR");
  cmd->add_option("--bus", a->bus, kBusHelp)->capture_default_str();
  cmd->add_option("--out", a->out, "directory for bus.log and telemetry.csv")->required();
  cmd->add_option("--for", a->for_s, "seconds to record (0 = until Ctrl-C)")
      ->check(port::finite_in(0, 1e7, "0 = until Ctrl-C"));
  cmd->add_option("--timeout", a->timeout,
                  "seconds without a status frame, once the controller was seen, that end the "
                  "recording (0 = never)")
      ->capture_default_str()
      ->check(port::finite_in(0, 1e7, "0 = never"));
  cmd->footer(
      "Exit codes: 0 ok, 1 bus or write error or the controller stopped answering, 2 bad input.");
  cmd->callback([a] { run_record(a->bus, a->out, a->for_s, a->timeout); });
}

}  // namespace hip::tools
