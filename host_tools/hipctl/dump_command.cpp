// host_tools/hipctl/dump_command.cpp: `hipctl dump --bus BUS [--count N] [--timeout S]`, the bus
// monitor: every frame as its candump log line (so the output still feeds canplayer after
// `cut`) followed by its meaning (frame_decoder.hpp: NMT, SYNC, PDO by the configured mapping,
// SDO with abort names, EMCY by name, heartbeat, the host protocol by its table).
#include <fmt/core.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <memory>
#include <string>

#include "firmware/port/linux/cli_checks.hpp"
#include "hal/can_text.hpp"
#include "hal/linux/monotonic_clock.hpp"
#include "host_tools/hipctl/bus_arg.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/commands.hpp"
#include "host_tools/hipctl/frame_decoder.hpp"
#include "host_tools/hipctl/log_stamps.hpp"

namespace hip::tools {

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_dump_signal(int) { g_stop = true; }

void run_dump(const std::string& spec, long count, double timeout_s) {
  if (count < 0) throw BadInput(fmt::format("--count {}: must be at least 0", count));
  if (timeout_s < 0) throw BadInput(fmt::format("--timeout {}: must be at least 0", timeout_s));
  auto bus = open_bus_or_throw(spec);
  const std::string channel(hal::log_channel_name(spec));
  std::signal(SIGINT, on_dump_signal);
  std::signal(SIGTERM, on_dump_signal);
  const hal::Clock& clock = hal::monotonic_clock();
  const hal::Nanos end =
      timeout_s > 0 ? clock.now() + static_cast<hal::Nanos>(timeout_s * 1e9) : INT64_MAX;
  LogStamps stamps;
  long got = 0;
  while (!g_stop && (count == 0 || got < count)) {
    const hal::Nanos now = clock.now();
    if (now >= end) break;
    hal::CanFrame f;
    const hal::RecvResult r = bus->receive(f, std::min(end, now + 100'000'000));
    if (r.status == hal::RecvStatus::kFrame) {
      const std::string line = hal::format_candump_log(f, stamps.wall(f, clock.now()), channel);
      fmt::print("{:<42} {}\n", line, decode_frame(f));
      std::fflush(stdout);
      ++got;
    } else if (r.status == hal::RecvStatus::kDown || r.status == hal::RecvStatus::kIoError) {
      throw Failure(fmt::format("bus '{}': receive failed", spec));
    }
  }
  if (count > 0 && got < count && !g_stop) {
    throw Failure(
        fmt::format("bus '{}': {} of {} frames within {} s", spec, got, count, timeout_s));
  }
}

}  // namespace

void add_dump_command(CLI::App& app) {
  struct Args {
    std::string bus = kDefaultBus;
    long count = 0;
    double timeout = 0;
  };
  auto a = std::make_shared<Args>();
  auto* cmd =
      app.add_subcommand("dump", "bus monitor: every frame as a candump line and its meaning");
  cmd->add_option("--bus", a->bus, kBusHelp)->capture_default_str();
  cmd->add_option("--count", a->count, "stop after N frames (exit 1 if --timeout passes first)");
  cmd->add_option("--timeout", a->timeout, "stop after S seconds (0 = until Ctrl-C)")
      ->check(port::finite_in(0, 1e7, "0 = until Ctrl-C"));
  cmd->footer("Exit codes: 0 ok, 1 bus error or fewer than --count frames in time, 2 bad input.");
  cmd->callback([a] { run_dump(a->bus, a->count, a->timeout); });
}

}  // namespace hip::tools
