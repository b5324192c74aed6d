// host_tools/hipctl/can_commands.cpp: `hipctl can send BUS FRAME` and `hipctl can dump BUS`, with
// can-utils' syntax and output so habits carry over: cansend frames (123#DEADBEEF,
// 1F334455#00, 123#R) and candump log lines ("(1700000000.123456) vcan0 123#DEADBEEF", the
// format of `candump -L`, readable by canplayer and python-can's log reader). BUS is a bus
// string (hal/open_bus.hpp). dump runs until Ctrl-C, or for --count N frames, or --timeout S.
#include <fmt/core.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <string>

#include "firmware/port/linux/cli_checks.hpp"
#include "hal/can_text.hpp"
#include "hal/linux/monotonic_clock.hpp"
#include "host_tools/hipctl/bus_arg.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/commands.hpp"
#include "host_tools/hipctl/log_stamps.hpp"

namespace hip::tools {

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop = true; }

const char* send_status_text(hal::SendStatus s) {
  switch (s) {
    case hal::SendStatus::kOk:
      return "ok";
    case hal::SendStatus::kQueueFull:
      return "transmit queue full";
    case hal::SendStatus::kBusOff:
      return "controller is bus-off";
    case hal::SendStatus::kDown:
      return "interface is down";
    case hal::SendStatus::kInvalidFrame:
      return "invalid frame";
    case hal::SendStatus::kIoError:
      return "I/O error";
  }
  return "unknown";
}

const char* state_text(hal::BusState s) {
  switch (s) {
    case hal::BusState::kErrorActive:
      return "error-active";
    case hal::BusState::kErrorWarning:
      return "error-warning";
    case hal::BusState::kErrorPassive:
      return "error-passive";
    case hal::BusState::kBusOff:
      return "bus-off";
    case hal::BusState::kDown:
      return "down";
  }
  return "unknown";
}

void run_send(const std::string& bus_spec, const std::string& frame_text) {
  const hal::CanTextResult f = hal::parse_cansend(frame_text);
  if (!f.ok) throw BadInput(f.error);
  auto bus = open_bus_or_throw(bus_spec);
  const hal::SendStatus s = bus->send(f.frame);
  if (s != hal::SendStatus::kOk)
    throw Failure(fmt::format("bus '{}': send failed: {}", bus_spec, send_status_text(s)));
}

void run_dump(const std::string& bus_spec, long count, double timeout_s) {
  if (count < 0) throw BadInput(fmt::format("--count {}: must be at least 0", count));
  if (timeout_s < 0) throw BadInput(fmt::format("--timeout {}: must be at least 0", timeout_s));
  auto bus = open_bus_or_throw(bus_spec);
  const std::string channel(hal::log_channel_name(bus_spec));
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const hal::Clock& clock = hal::monotonic_clock();
  const hal::Nanos start = clock.now();
  const hal::Nanos end =
      timeout_s > 0 ? start + static_cast<hal::Nanos>(timeout_s * 1e9) : INT64_MAX;
  LogStamps stamps;
  long got = 0;
  while (!g_stop && (count == 0 || got < count)) {
    const hal::Nanos now = clock.now();
    if (now >= end) break;
    // Wake at least every 100 ms so Ctrl-C is honoured even on a silent bus.
    const hal::Nanos deadline = std::min(end, now + 100'000'000);
    hal::CanFrame frame;
    const hal::RecvResult r = bus->receive(frame, deadline);
    switch (r.status) {
      case hal::RecvStatus::kFrame:
        std::fputs(hal::format_candump_log(frame, stamps.wall(frame, clock.now()), channel).c_str(),
                   stdout);
        std::fputc('\n', stdout);
        std::fflush(stdout);
        ++got;
        break;
      case hal::RecvStatus::kError:
        std::fprintf(stderr, "hipctl: bus '%s': %s (error class 0x%X, tec %u, rec %u)\n",
                     bus_spec.c_str(), state_text(r.error.state), r.error.error_class,
                     r.error.tx_errors, r.error.rx_errors);
        break;
      case hal::RecvStatus::kTimeout:
        break;
      case hal::RecvStatus::kDown:
        throw Failure(fmt::format("bus '{}': interface is down", bus_spec));
      case hal::RecvStatus::kIoError:
        throw Failure(fmt::format("bus '{}': receive failed (I/O error)", bus_spec));
    }
  }
  if (count > 0 && got < count && !g_stop) {
    throw Failure(fmt::format("bus '{}': timeout after {} s with {} of {} frames", bus_spec,
                              timeout_s, got, count));
  }
}

}  // namespace

void add_can_commands(CLI::App& app) {
  auto* can = app.add_subcommand("can", "send and dump CAN frames (can-utils syntax)");
  can->require_subcommand(1);

  auto* send = can->add_subcommand(
      "send", "send one frame, e.g. `hipctl can send socketcan:vcan0 123#DEADBEEF`");
  auto bus_send = std::make_shared<std::string>();
  auto frame = std::make_shared<std::string>();
  send->add_option("BUS", *bus_send, "bus string: socketcan:IF, udp:GROUP:PORT or virtual:NAME")
      ->required();
  send->add_option("FRAME", *frame, "cansend frame: 123#DEADBEEF, 1F334455#00, 123#R")->required();
  send->callback([bus_send, frame] { run_send(*bus_send, *frame); });

  auto* dump =
      can->add_subcommand("dump", "print received frames as candump log lines until Ctrl-C");
  auto bus_dump = std::make_shared<std::string>();
  auto count = std::make_shared<long>(0);
  auto timeout = std::make_shared<double>(0.0);
  dump->add_option("BUS", *bus_dump, "bus string: socketcan:IF, udp:GROUP:PORT or virtual:NAME")
      ->required();
  dump->add_option("--count", *count, "stop after N frames (fails if --timeout passes first)");
  dump->add_option("--timeout", *timeout, "stop after S seconds")->check(port::finite_in(0, 1e7));
  dump->callback([bus_dump, count, timeout] { run_dump(*bus_dump, *count, *timeout); });
}

}  // namespace hip::tools
