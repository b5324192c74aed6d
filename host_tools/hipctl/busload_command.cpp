// host_tools/hipctl/busload_command.cpp: `hipctl busload [--bitrate B] [--period-us P]
// [--drives N] [--torque-probe] [--json]`: the computed bus-load figures of the configuration
// (bus_load.hpp, where each is defined; the same function prints hip-firmware's start-up line): the
// cyclic worst case (SYNC + the synchronous PDOs of firmware/canopen/pdo_layout.hpp per drive, each
// frame at the Davis et al. 2007 stuffing bound, 55 + 10n bits; nominal 47 + 8n alongside) against
// its 60 % budget, and the load with host traffic (plus the controller's one 8-byte host frame per
// period) against 70 %. --torque-probe: the same with one drive's TPDO1 carrying 6077 too (the
// torque probe, pdo_layout.hpp) and the host frame every other period, as the controller runs it
// then. The measured worst cycle is hip-sim's (lockstep).
#include <fmt/core.h>

#include <string>

#include "firmware/app/host_protocol.hpp"
#include "firmware/canopen/bus_load.hpp"
#include "firmware/canopen/canopen_master.hpp"
#include "firmware/port/linux/cli_checks.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/commands.hpp"
#include "host_tools/hipctl/parse.hpp"

namespace hip::tools {
namespace {

struct BusloadOptions {
  std::string bitrate = "1000000";
  std::string period_us = "1000";
  std::string drives = "3";
  bool torque_probe = false;
  bool json = false;
};

long checked(std::string_view what, const std::string& text, long lo, long hi) {
  const long v = parse_integer(what, text);
  if (v < lo || v > hi) {
    throw BadInput(fmt::format("{}: {} is outside {}..{}", what, v, lo, hi));
  }
  return v;
}

void run_busload(const BusloadOptions& o) {
  using namespace hip::canopen;
  const auto bitrate =
      static_cast<std::uint32_t>(checked("--bitrate", o.bitrate, 10'000, 1'000'000));
  const hal::Nanos period = 1000 * checked("--period-us", o.period_us, 100, 1'000'000);
  MasterConfig m{};  // the controller's drives and PDO layout, with --drives of them
  m.drive_count = static_cast<std::uint8_t>(checked("--drives", o.drives, 1, 8));
  BusLoadInput in = bus_load_input(m, bitrate, period, app::host::kFramesPerPeriod);
  if (o.torque_probe) {
    in.probed_drives = 1;
    in.probe_layout = with_torque_actual(in.layout);
    in.host_frame_periods = kProbeHostFramePeriods;
  }
  const BusLoad b = cyclic_bus_load(in);
  const bool ok = b.worst_pct <= kCyclicLoadBudgetPct;
  const bool host_ok = b.with_host_pct <= kWithHostLoadBudgetPct;
  if (o.json) {
    fmt::print(
        "{{\"bitrate\": {}, \"period_us\": {}, \"drives\": {}, \"cyclic_frames\": {:g}, "
        "\"cyclic_worst_case_bits\": {:g}, \"cyclic_nominal_bits\": {:g}, "
        "\"cyclic_worst_case_pct\": {:.2f}, "
        "\"cyclic_nominal_pct\": {:.2f}, \"cyclic_budget_pct\": {:g}, \"cyclic_within_budget\": "
        "{}, "
        "\"host_frames\": {}, \"with_host_traffic_bits\": {:g}, \"with_host_traffic_pct\": {:.2f}, "
        "\"with_host_traffic_budget_pct\": {:g}, \"with_host_traffic_within_budget\": {}, "
        "\"torque_probe_drives\": {}, \"host_frame_periods\": {}}}\n",
        in.bitrate, in.period_us, in.drives, b.frames, b.worst_bits, b.nominal_bits, b.worst_pct,
        b.nominal_pct, kCyclicLoadBudgetPct, ok ? "true" : "false", in.host_frames,
        b.with_host_bits, b.with_host_pct, kWithHostLoadBudgetPct, host_ok ? "true" : "false",
        in.probed_drives, in.host_frame_periods);
    return;
  }
  fmt::print("cyclic CANopen traffic per {} us at {} bit/s, {} drive(s)\n", in.period_us,
             in.bitrate, in.drives);
  fmt::print("  {:<34} {:>6} {:>10} {:>10}\n", "frame", "bytes", "nominal", "worst");
  fmt::print("  {:<34} {:>6} {:>10} {:>10}\n", "SYNC", 0, frame_bits_nominal(0),
             frame_bits_worst(0));
  auto rows = [&](const char* kind, const auto& chans, std::uint8_t count, std::uint32_t drives) {
    for (std::size_t i = 0; i < count; ++i) {
      const PdoChannel& c = chans[i];
      if (!c.cyclic() || drives == 0) continue;
      const unsigned n = c.mapping.bytes();
      fmt::print("  {:<34} {:>6} {:>10} {:>10}\n",
                 fmt::format("{}{} (type {}) x {}", kind, c.number, c.transmission_type, drives), n,
                 drives * frame_bits_nominal(n), drives * frame_bits_worst(n));
    }
  };
  if (in.probed_drives == 0) {
    rows("RPDO", in.layout.rpdo, in.layout.rpdo_count, in.drives);
    rows("TPDO", in.layout.tpdo, in.layout.tpdo_count, in.drives);
  } else {  // the probed drive's TPDO1 on its own row
    const std::uint32_t plain = in.drives - in.probed_drives;
    rows("RPDO", in.layout.rpdo, in.layout.rpdo_count, in.drives);
    rows("TPDO", in.layout.tpdo, in.layout.tpdo_count, plain);
    rows("torque probe TPDO", in.probe_layout.tpdo, in.probe_layout.tpdo_count, in.probed_drives);
  }
  fmt::print("  {:<34} {:>6} {:>10g} {:>10g}  bits\n", "cyclic total", "", b.nominal_bits,
             b.worst_bits);
  fmt::print("  {:<34} {:>6} {:>10} {:>10g}  bits\n",
             in.host_frame_periods > 1 ? fmt::format("host protocol frames x {} / {} periods",
                                                     in.host_frames, in.host_frame_periods)
                                       : fmt::format("host protocol frames x {}", in.host_frames),
             8, "", b.host_bits);
  fmt::print("cyclic worst case: {:.1f} % (nominal {:.1f} %; budget {:g} %: {})\n", b.worst_pct,
             b.nominal_pct, kCyclicLoadBudgetPct, ok ? "ok" : "OVER BUDGET");
  fmt::print("with host traffic: {:.1f} % (budget {:g} %: {})\n", b.with_host_pct,
             kWithHostLoadBudgetPct, host_ok ? "ok" : "OVER BUDGET");
  fmt::print(
      "heartbeats, EMCY, event-driven PDOs (controlword RPDO2, statusword TPDO2) and SDO use the "
      "remaining {:.1f} % (the host frame steps aside in a period with a heartbeat or an "
      "event-timer "
      "PDO)\n",
      100.0 - b.with_host_pct);
}

}  // namespace

void add_busload_command(CLI::App& app) {
  auto opts = std::make_shared<BusloadOptions>();
  auto* cmd = app.add_subcommand("busload", "cyclic CAN bus load of the configured PDO set");
  cmd->add_option("--bitrate", opts->bitrate, "CAN bit rate in bit/s (default 1000000)");
  cmd->add_option("--period-us", opts->period_us, "SYNC period in microseconds (default 1000)")
      ->check(port::finite_in(100, 100000));
  cmd->add_option("--drives", opts->drives, "number of drives, 1..8 (default 3)");
  cmd->add_flag("--torque-probe", opts->torque_probe,
                "with the torque probe on one drive (hipctl capture --torque-actual N): its TPDO1 "
                "carries 6077 too, the host frame comes every other period");
  cmd->add_flag("--json", opts->json, "machine-readable output");
  cmd->callback([opts] { run_busload(*opts); });
}

}  // namespace hip::tools
