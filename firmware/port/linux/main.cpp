// firmware/port/linux/main.cpp: `hip-firmware`, the controller firmware on Linux.
//
//   hip-firmware --bus BUS [--config FILE] [--duration S] [--trajectory paper|none]
//                [--auto-enable] [--stop-after-trajectory] [--telemetry FILE]
//                [--collect-offset-us US] [--missing-tpdo-cycles N] [--param-store FILE]
//                [--drive-consumer-ms MS] [--drive-heartbeat-timeout-ms MS]
//
// The same firmware core (firmware/app ControllerNode) as the MCU's, on a real-time thread:
// absolute-deadline sleeps (hal::PeriodicTicker: clock_nanosleep TIMER_ABSTIME on
// CLOCK_MONOTONIC), SCHED_FIFO and mlockall where permitted (otherwise one warning and best
// effort). BUS as everywhere (hal/open_bus.hpp). --config loads the model parameters from TOML;
// --param-store FILE instead keeps them as the MCU does, in a parameter record that hipctl params
// upload writes and the next start uses (file_param_storage.hpp, firmware/app/param_service.hpp:
// no record -> the compiled-in defaults; a refused record -> motion locked). --auto-enable and
// --trajectory script a session without a host tool: enable once the drives are configured, then
// run the paper trajectory (eq. 36). SIGINT/SIGTERM, --duration or --stop-after-trajectory (the
// scripted trajectory has finished, or a fault ended the session) end the run cleanly: the drives
// are disabled, their statuswords confirm it, then NMT pre-operational; the period jitter
// statistics and the feedback timing (when the TPDOs arrived after each SYNC, feedback_timing.hpp)
// are printed at exit. How late feedback may be is a property of the bus kind
// (app::FeedbackTolerance, node_config.hpp): socketcan:IF is CAN (TPDOs collected until 500 us,
// feedback_missing and cycle_overrun after 3 cycles), udp and virtual:NAME are a software bus (800
// us, 10 cycles); --collect-offset-us and
// --missing-tpdo-cycles override it (a vcan interface between processes is a software bus too).
// The choice is printed at start-up. --drive-consumer-ms and --drive-heartbeat-timeout-ms lengthen
// the two heartbeat watches (the drives' on the controller, the controller's on the drives) for
// a bench whose processes can stall for longer than the defaults allow.
// The main thread never touches the node while the loop runs: it drains the telemetry ring
// (lock-free, single producer / single consumer) to print mode changes and to write the CSV,
// which is handed to the kernel after every drain in whole lines (hal/linux/line_log.hpp): a
// killed process leaves it complete up to its last 20 ms, never ending inside a line.
// Exit codes: 0 clean run and shutdown, 1 the drives never came up or the shutdown was not
// confirmed, 2 bad arguments (one line on stderr: unknown bus, unreadable config, bad value),
// 3 the run ended with a latched fault (shut down cleanly, but a session that a fault ended, and
// that no reset cleared, is not a success).
#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>

#include "firmware/app/controller_node.hpp"
#include "firmware/app/host_protocol.hpp"
#include "firmware/canopen/bus_load.hpp"
#include "firmware/model/default_parameters.hpp"
#include "firmware/model/params_toml.hpp"
#include "firmware/port/linux/cli_checks.hpp"
#include "firmware/port/linux/feedback_timing.hpp"
#include "firmware/port/linux/file_param_storage.hpp"
#include "firmware/port/linux/jitter_report.hpp"
#include "firmware/port/linux/rt_setup.hpp"
#include "hal/linux/line_log.hpp"
#include "hal/linux/monotonic_clock.hpp"
#include "hal/open_bus.hpp"

namespace {

using namespace hip;

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }

constexpr int kRtPriority = 80;

struct Options {
  std::string bus, config, trajectory = "none", telemetry, param_store;
  double duration = 0;                 // s, 0 = until a signal
  int collect_offset_us = 0;           // 0: the bus kind's (node_config.hpp)
  int missing_tpdo_cycles = 0;         // 0: the bus kind's
  int drive_consumer_ms = 0;           // 0: drive_config.hpp's (the drives' watch on our heartbeat)
  int drive_heartbeat_timeout_ms = 0;  // 0: canopen_master.hpp's (our watch on theirs)
  bool auto_enable = false;
  bool stop_after_trajectory = false;
  bool uncalibrated = false;
  bool assume_home_pose = false;
};

// socketcan:IF is CAN; udp[...] and virtual:NAME are software buses (node_config.hpp).
app::BusKind bus_kind_of(const std::string& bus) {
  return bus.rfind("socketcan", 0) == 0 ? app::BusKind::kCan : app::BusKind::kSoftware;
}

struct RunResult {
  bool configured = false;
  bool shutdown_confirmed = false;
  // The fault latched when the shutdown began (none: the run was not ended by a fault).
  control::FaultCode ended_in_fault = control::FaultCode::kNone;
};

constexpr int kExitEndedInFault = 3;

// The scripted host: enable, then the trajectory, each once; frames go through the same decoder
// as the bus's (ControllerNode::local_host_frame).
class Script {
 public:
  explicit Script(const Options& o) : o_(o) {}
  void step(app::ControllerNode& node) {
    const control::Mode m = node.controller().mode();
    if (o_.auto_enable && m == control::Mode::kReady && !enable_sent_) {
      node.local_host_frame(command(app::host::Command::kEnable, 1, 0));
      enable_sent_ = true;
    }
    if (o_.trajectory == "paper" && m == control::Mode::kEnabled && !run_sent_) {
      node.local_host_frame(command(app::host::Command::kRunTrajectory, 2, 0));
      run_sent_ = true;
    }
    if (run_sent_ && m == control::Mode::kMoving) moved_ = true;
  }
  // The scripted session is over: the trajectory ran and the core left the moving mode (done,
  // stopped or faulted), or a fault ended it before (a fault waits for a reset that no one sends).
  bool session_over(const app::ControllerNode& node) const {
    const control::Mode m = node.controller().mode();
    return (moved_ && m != control::Mode::kMoving) || m == control::Mode::kFault;
  }

 private:
  static hal::CanFrame command(app::host::Command c, std::uint8_t seq, std::uint16_t arg) {
    return app::host::command_frame(c, seq, arg);
  }
  const Options& o_;
  bool enable_sent_ = false, run_sent_ = false, moved_ = false;
};

void control_loop(app::ControllerNode& node, const Options& o, port::JitterReport& jitter,
                  std::atomic<bool>& done, RunResult& result) {
  const hal::Clock& clock = hal::monotonic_clock();
  const hal::Nanos period = node.config().period;
  const hal::Nanos start = clock.now();
  const hal::Nanos end =
      o.duration > 0 ? start + static_cast<hal::Nanos>(o.duration * 1e9) : INT64_MAX;
  hal::PeriodicTicker ticker(period, start);
  Script script(o);
  node.start(start);
  hal::Nanos last = start;
  bool first = true;
  int after_done = 0;
  for (;;) {
    const hal::Tick tick = ticker.wait_next();
    const hal::Nanos now = clock.now();
    node.begin_cycle(now, tick.missed);
    script.step(node);
    node.finish_cycle(clock.now(), tick.scheduled + node.config().collect_offset);
    if (!first) jitter.add(now - last - period, tick.late);
    jitter.add_misses(tick.missed);
    first = false;
    last = now;
    result.configured = result.configured || node.master().operational();
    const bool finished = o.stop_after_trajectory && script.session_over(node);
    if ((g_stop.load() || now >= end || finished) &&
        node.shutdown_state() == app::ShutdownState::kRunning) {
      const auto& sup = node.controller().supervisor();
      if (node.controller().mode() == control::Mode::kFault && sup.count() > 0)
        result.ended_in_fault = sup.fault(0).code;
      node.request_shutdown(now);
    }
    if (node.shutdown_done() && ++after_done > 2) break;  // the NMT frame is out
  }
  result.shutdown_confirmed = node.shutdown_confirmed();
  done.store(true);
}

constexpr const char* kCsvHeader =
    "cycle,t_s,mode,phase,fault_count,first_fault,q_d1,q_d2,q_d3,q1,q2,q3,"
    "theta_d1,theta_d2,theta_d3,theta1,theta2,theta3,tau1,tau2,tau3,"
    "tau_ff1,tau_ff2,tau_ff3,control_ns_max,jitter_ns_p99,deadline_misses,t_mono_ns";

// One CSV row appended to `line` (without its newline).
void format_csv_row(std::string& line, const control::TelemetryRecord<double>& r, hal::Nanos t0) {
  char b[160];
  std::snprintf(b, sizeof b, "%llu,%.6f,%s,%d,%u,%s", static_cast<unsigned long long>(r.cycle),
                static_cast<double>(r.now_ns - t0) * 1e-9,
                std::string(control::mode_name(r.mode)).c_str(), static_cast<int>(r.phase),
                static_cast<unsigned>(r.fault_count),
                std::string(control::fault_name(r.first_fault)).c_str());
  line += b;
  for (const auto* a :
       {&r.q_desired, &r.q_estimate, &r.theta_desired, &r.theta, &r.torque, &r.torque_feedforward})
    for (double v : *a) {
      std::snprintf(b, sizeof b, ",%.7g", v);
      line += b;
    }
  std::snprintf(b, sizeof b, ",%lld,%lld,%u,%lld", static_cast<long long>(r.control_ns_max),
                static_cast<long long>(r.jitter_ns_p99), r.deadline_misses,
                static_cast<long long>(r.now_ns));
  line += b;
}

int run(const Options& o) {
  model::Parameters<double> params = model::default_parameters<double>();
  if (!o.config.empty()) params = model::load_parameters(o.config);  // throws: one line, exit 2
  if (!o.config.empty() && !o.param_store.empty())
    throw std::invalid_argument(
        "--config and --param-store: give one (the store's record is the parameter set)");
  std::unique_ptr<port::FileParamStorage> store;
  app::BootParameters boot{};
  if (!o.param_store.empty()) {
    store = std::make_unique<port::FileParamStorage>(o.param_store);
    if (!store->error().empty()) throw std::invalid_argument(store->error());
    boot = app::boot_parameters(store.get(), params);
    params = boot.params;
    char boot_text[256];
    std::fprintf(stderr, "hip-firmware: %s\n",
                 std::string(app::boot_line(boot, boot_text)).c_str());
  }
  if (o.trajectory != "paper" && o.trajectory != "none")
    throw std::invalid_argument("--trajectory: '" + o.trajectory + "' is not paper or none");
  if (!(o.duration >= 0)) throw std::invalid_argument("--duration: must be >= 0 s");

  // Streamed: complete up to the last drain (every 20 ms) when the process is killed. Opened
  // before the bus: a path that cannot be written is refused before anything starts.
  hal::LineLog csv;
  if (!o.telemetry.empty()) {
    if (const std::string e = csv.open(o.telemetry, "telemetry CSV"); !e.empty())
      throw std::invalid_argument("--telemetry: " + e);
    csv.line(kCsvHeader, hal::monotonic_clock().now());
    csv.flush();
  }
  hal::OpenBusResult opened = hal::open_bus(o.bus);
  if (!opened) throw std::invalid_argument(opened.error);

  if (o.collect_offset_us != 0 && (o.collect_offset_us < 50 || o.collect_offset_us > 950))
    throw std::invalid_argument("--collect-offset-us: " + std::to_string(o.collect_offset_us) +
                                " is outside 50..950");
  const app::BusKind kind = bus_kind_of(o.bus);
  app::NodeConfig cfg = app::make_node_config(params, kind);
  // The drives' watch on the controller's heartbeat must outlast one period of it.
  const int producer_ms = cfg.master.controller_heartbeat_ms;
  if (o.drive_consumer_ms != 0 &&
      (o.drive_consumer_ms <= producer_ms || o.drive_consumer_ms > 1000))
    throw std::invalid_argument("--drive-consumer-ms: " + std::to_string(o.drive_consumer_ms) +
                                " is outside " + std::to_string(producer_ms + 1) +
                                "..1000 (longer than the controller's " +
                                std::to_string(producer_ms) + " ms heartbeat)");
  if (o.drive_consumer_ms != 0)
    cfg.master.drive_params.drive_consumer_ms = static_cast<std::uint16_t>(o.drive_consumer_ms);
  // The controller's watch on a drive's heartbeat must outlast one period of it.
  const int drive_producer_ms = cfg.master.drive_params.drive_heartbeat_ms;
  if (o.drive_heartbeat_timeout_ms != 0 &&
      (o.drive_heartbeat_timeout_ms <= drive_producer_ms || o.drive_heartbeat_timeout_ms > 1000))
    throw std::invalid_argument(
        "--drive-heartbeat-timeout-ms: " + std::to_string(o.drive_heartbeat_timeout_ms) +
        " is outside " + std::to_string(drive_producer_ms + 1) + "..1000 (longer than the " +
        "drives' " + std::to_string(drive_producer_ms) + " ms heartbeat)");
  if (o.drive_heartbeat_timeout_ms != 0)
    cfg.master.drive_heartbeat_timeout_ms =
        static_cast<std::uint16_t>(o.drive_heartbeat_timeout_ms);
  // Feedback is watched no more loosely than the drives' heartbeats: a drive process that stopped
  // is caught as feedback_missing at the latest when its heartbeat would be.
  const int most_missing =
      static_cast<int>(cfg.master.drive_heartbeat_timeout_ms * hal::Nanos{1'000'000} / cfg.period);
  if (o.missing_tpdo_cycles < 0 || o.missing_tpdo_cycles > most_missing)
    throw std::invalid_argument("--missing-tpdo-cycles: " + std::to_string(o.missing_tpdo_cycles) +
                                " is outside 1.." + std::to_string(most_missing) +
                                " (at most the " +
                                std::to_string(cfg.master.drive_heartbeat_timeout_ms) +
                                " ms the controller waits for a drive's heartbeat)");
  if (o.collect_offset_us != 0)
    cfg.collect_offset = static_cast<hal::Nanos>(o.collect_offset_us) * 1000;
  if (o.missing_tpdo_cycles != 0)
    cfg.controller.supervisor.tpdo_missing_cycles = o.missing_tpdo_cycles;
  if (o.uncalibrated && o.assume_home_pose)
    throw std::invalid_argument(
        "--uncalibrated and --assume-home-pose: give one (the zero offsets are unknown or known)");
  {  // the start-up mode: node_config.hpp, offsets_known_at_power_up
    const model::HomingParameters<double> h = o.config.empty()
                                                  ? model::HomingParameters<double>{}
                                                  : model::load_homing_parameters(o.config);
    cfg.homing = app::make_homing_plans(
        h, params.encoder.counts_per_turn,
        {params.drive[0].gear_ratio, params.drive[1].gear_ratio, params.drive[2].gear_ratio});
    cfg.offsets_known =
        !o.uncalibrated && app::offsets_known_at_power_up(params, o.assume_home_pose);
    if (cfg.offsets_known) {
      std::fprintf(stderr, "hip-firmware: zero offsets known at power-up (%s)\n",
                   o.assume_home_pose ? "--assume-home-pose: the joint powered up at the home pose"
                                      : "absolute encoders");
    } else {
      std::fprintf(stderr,
                   "hip-firmware: zero offsets unknown (%s): homing_required until `hipctl home` "
                   "(method %d)\n",
                   o.uncalibrated ? "--uncalibrated" : "incremental encoders", h.method);
    }
  }
  std::fprintf(
      stderr,
      "hip-firmware: %s: TPDOs collected until %lld us after the SYNC, feedback_missing after %d "
      "cycles without one, cycle_overrun after %d late cycles%s\n",
      std::string(app::bus_kind_name(kind)).c_str(),
      static_cast<long long>(cfg.collect_offset / 1000),
      cfg.controller.supervisor.tpdo_missing_cycles, cfg.controller.supervisor.overrun_cycles,
      (o.collect_offset_us != 0 || o.missing_tpdo_cycles != 0) ? " (set on the command line)" : "");
  std::fprintf(stderr,
               "hip-firmware: heartbeats: the drives hold by themselves %d ms after the "
               "controller's last, drive_heartbeat_lost %d ms after a drive's last%s\n",
               cfg.master.drive_params.drive_consumer_ms, cfg.master.drive_heartbeat_timeout_ms,
               (o.drive_consumer_ms != 0 || o.drive_heartbeat_timeout_ms != 0)
                   ? " (set on the command line)"
                   : "");
  const std::size_t samples =
      static_cast<std::size_t>(o.duration > 0 ? o.duration * 1100 + 1000 : 600'000);
  port::FeedbackTimingBus timed_bus(*opened.bus, hal::monotonic_clock(), cfg.collect_offset,
                                    3 * samples);
  auto node = std::make_unique<app::ControllerNode>(timed_bus, hal::monotonic_clock(), cfg);
  if (store) node->attach_params(store.get(), boot.motion_locked);
  char line[256];
  node->describe_bus_load(line);
  std::fprintf(stderr, "hip-firmware: %s\n", line);

  port::JitterReport jitter(samples);
  const port::RtResult mem = port::lock_memory();

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::atomic<bool> done{false};
  RunResult result;
  std::thread rt([&] { control_loop(*node, o, jitter, done, result); });
  const port::RtResult sched = port::make_realtime(rt, kRtPriority);
  if (!mem.ok || !sched.ok) {
    std::fprintf(stderr, "hip-firmware: warning: running best effort (%s%s%s)\n",
                 mem.warning.c_str(), (!mem.ok && !sched.ok) ? "; " : "", sched.warning.c_str());
  }
  std::fprintf(stderr, "hip-firmware: 1 kHz on %s; Ctrl-C to stop\n", o.bus.c_str());

  // Outside the cycle: drain the telemetry, report mode changes, write the CSV.
  control::Mode mode = control::Mode::kBoot;
  control::FaultCode fault = control::FaultCode::kNone;
  hal::Nanos t0 = 0;
  control::TelemetryRecord<double> rec;
  auto drain = [&] {
    while (node->telemetry().pop(rec)) {
      if (t0 == 0) t0 = rec.now_ns;
      if (rec.mode != mode) {
        std::fprintf(stderr, "hip-firmware: mode %s at %.3f s\n",
                     std::string(control::mode_name(rec.mode)).c_str(),
                     static_cast<double>(rec.now_ns - t0) * 1e-9);
        mode = rec.mode;
      }
      if (rec.first_fault != fault) {
        if (rec.first_fault != control::FaultCode::kNone)
          std::fprintf(stderr, "hip-firmware: fault %s (%u latched)\n",
                       std::string(control::fault_name(rec.first_fault)).c_str(),
                       unsigned{rec.fault_count});
        fault = rec.first_fault;
      }
      if (csv.is_open()) {
        format_csv_row(csv.begin_line(), rec, t0);
        csv.end_line(rec.now_ns);
      }
    }
    csv.flush();
  };
  while (!done.load()) {
    drain();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  rt.join();
  drain();
  const std::string csv_error = csv.close();

  for (std::size_t i = 0; i < node->master().drive_count(); ++i) {
    const auto& fb = node->master().feedback(i);
    std::fprintf(
        stderr,
        "hip-firmware: drive %u: %s (statusword 0x%04X, %u EMCY, last 0x%04X, %llu TPDOs missed, "
        "%u reboots reconfigured)\n",
        unsigned{cfg.master.drives[i].node},
        std::string(canopen::cia402::state_name(fb.state)).c_str(), unsigned{fb.statusword},
        unsigned{fb.emcy_count}, unsigned{fb.last_emcy},
        static_cast<unsigned long long>(fb.tpdo_missed), unsigned{fb.reboots});
  }
  const canopen::MasterCounters& mc = node->master().counters();
  std::fprintf(
      stderr,
      "hip-firmware: bus: %llu SYNCs sent, %llu RPDOs, %llu frames received, %llu send failures\n",
      static_cast<unsigned long long>(mc.syncs_sent),
      static_cast<unsigned long long>(mc.rpdos_sent),
      static_cast<unsigned long long>(mc.frames_received),
      static_cast<unsigned long long>(mc.send_failures));
  jitter.print(stderr, node->counters().deadline_misses);
  timed_bus.print(stderr);
  if (node->telemetry().dropped() > 0)
    std::fprintf(stderr, "hip-firmware: %u telemetry records dropped\n",
                 node->telemetry().dropped());
  if (!result.configured) {
    const auto& e = node->master().error();
    std::fprintf(stderr, "hip-firmware: the drives never came up: %s (%s, node %u)\n",
                 std::string(canopen::master_phase_name(node->master().phase())).c_str(),
                 std::string(e.name()).c_str(), unsigned{e.node});
    return 1;
  }
  if (!result.shutdown_confirmed) {
    std::fprintf(stderr, "hip-firmware: shutdown: the drives did not confirm the disable\n");
    return 1;
  }
  std::fprintf(
      stderr,
      "hip-firmware: shutdown: drives disabled (statuswords confirm), NMT pre-operational sent\n");
  if (!csv_error.empty()) {  // a run whose log was lost is not a clean run
    std::fprintf(stderr, "hip-firmware: --telemetry: %s\n", csv_error.c_str());
    return 1;
  }
  if (result.ended_in_fault != control::FaultCode::kNone) {
    std::fprintf(stderr, "hip-firmware: the run ended with fault %s latched (no reset): exit %d\n",
                 std::string(control::fault_name(result.ended_in_fault)).c_str(),
                 kExitEndedInFault);
    return kExitEndedInFault;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hip-firmware: the hip joint controller (CANopen master, 1 kHz control) on Linux"};
  app.footer(
      "Exit codes: 0 clean run and shutdown; 1 the drives never came up, the shutdown was not "
      "confirmed "
      "or the telemetry log was lost; 2 bad arguments; 3 the run ended with a latched fault that "
      "no "
      "reset cleared (the drives were still shut down cleanly).");
  Options o;
  app.add_option("--bus", o.bus, "bus string: socketcan:IF, udp[:GROUP:PORT] or virtual:NAME")
      ->required();
  app.add_option("--config", o.config, "model parameters (TOML, config/default.toml layout)");
  app.add_option("--duration", o.duration,
                 "seconds to run, then shut down cleanly (0: until SIGINT)")
      ->check(port::finite_in(0, 1e7, "0 = until SIGINT"));
  app.add_option("--trajectory", o.trajectory,
                 "scripted motion once enabled: paper (eq. 36) or none");
  app.add_flag("--auto-enable", o.auto_enable, "enable the drives as soon as they are configured");
  app.add_flag(
      "--uncalibrated", o.uncalibrated,
      "the encoders' zero offsets are unknown, also with absolute encoders: wait in "
      "homing_required, "
      "motion refused, until `hipctl home` ([stops] and [homing] of --config); the default with "
      "incremental encoders ([encoder] absolute = false)");
  app.add_flag(
      "--assume-home-pose", o.assume_home_pose,
      "the joint powered up held at the home pose (theta = 0): start with the zero offsets known "
      "(ready, no homing) although the encoders are incremental");
  app.add_option(
      "--collect-offset-us", o.collect_offset_us,
      "TPDO collection deadline after the SYNC, us (default: 500 on CAN, 800 on a software bus)");
  app.add_option("--missing-tpdo-cycles", o.missing_tpdo_cycles,
                 "cycles without a fresh TPDO before feedback_missing (default: 3 on CAN, 10 on a "
                 "software bus)");
  app.add_option("--drive-consumer-ms", o.drive_consumer_ms,
                 "the drives' heartbeat consumer time on the controller (1016), ms: how long a "
                 "drive runs on without the controller before it holds by itself (default " +
                     std::to_string(canopen::DriveConfigParams{}.drive_consumer_ms) + ")");
  app.add_option(
      "--drive-heartbeat-timeout-ms", o.drive_heartbeat_timeout_ms,
      "how long the controller waits for a drive's heartbeat before drive_heartbeat_lost, "
      "ms (default " +
          std::to_string(canopen::MasterConfig{}.drive_heartbeat_timeout_ms) + ")");
  app.add_flag("--stop-after-trajectory", o.stop_after_trajectory,
               "shut down cleanly once the scripted trajectory has finished (or a fault ended it)");
  app.add_option("--telemetry", o.telemetry,
                 "write every cycle's telemetry record to this CSV file");
  app.add_option("--param-store", o.param_store,
                 "parameter record storage file (created if missing): hipctl params upload writes "
                 "it, the next start uses it");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "hip-firmware: %s\n", e.what());
    return 2;
  }
  try {
    return run(o);
  } catch (const std::exception& e) {  // bad input at the edge: one line naming it
    std::fprintf(stderr, "hip-firmware: %s\n", e.what());
    return 2;
  }
}
