// sim/runner/hip_sim_main.cpp: the `hip-sim` command.
//   hip-sim --lockstep --trajectory paper [--json] [--params FILE] [--mass-error 0.2] [--out DIR]
//       [--seed N] [--plots]
//   hip-sim --lockstep --identify --plant-perturbation SEED [--json] [--out DIR] [--plots]
//     dynamic identification on a perturbed plant (sim/runner/identify_command.hpp)
//     the closed loop (firmware node, bus, three drives, plant) in lockstep on the paper
//     trajectory, then the same run with the feedforward off; prints one JSON object (or a table);
//     --out's logs (closed_loop.csv, closed_loop_bus.log, pid_only.csv) stream to disk as the run
//     makes them, so a killed run leaves them complete up to its last 50 ms of virtual time
//   hip-sim --lockstep --scenario NAME [--params FILE] [--seed N] [--json]
//     one row of the fault-reaction policy (sim/runner/scenarios.hpp): pose_drift_deg, recovered,
//     faults; exit status 1 when it did not recover
//   hip-sim --bus BUS [--params FILE] [--nodes 1,2,3] [--duration S] [--out DIR] [--plots]
//       [--pose-log FILE]
//     the drives and the plant in real time on a bus, for a firmware running as its own process
//     (run it under `chrt -f 70` where permitted: a 10 kHz loop on a loaded machine otherwise
//     falls behind); --pose-log writes the true pose with CLOCK_MONOTONIC stamps
// Bad input: one line "hip-sim: error: ..." and exit status 2; a stalled or failed run: 1.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "firmware/model/default_parameters.hpp"
#include "firmware/model/params_toml.hpp"
#include "firmware/port/linux/cli_checks.hpp"
#include "hal/linux/text_file.hpp"
#include "sim/runner/homing_run.hpp"
#include "sim/runner/identify_command.hpp"
#include "sim/runner/load_tuned_gains.hpp"
#include "sim/runner/lockstep_log_streams.hpp"
#include "sim/runner/paper_run.hpp"
#include "sim/runner/plot.hpp"
#include "sim/runner/realtime_sim.hpp"
#include "sim/runner/scenarios.hpp"
#include "sim/runner/step_response.hpp"

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

std::string json_array(const std::array<double, 3>& a) {
  return fmt::format("[{:.6g}, {:.6g}, {:.6g}]", a[0], a[1], a[2]);
}

int run_lockstep(const hip::model::Parameters<double>& model, double mass_error, std::uint64_t seed,
                 const std::string& out, bool plots, bool json, double bandwidth,
                 double cutoff_ratio) {
  using namespace hip::sim::runner;
  const auto plant = scale_masses(model, 1.0 + mass_error);
  LockstepOptions ff = paper_options(model, plant, true, bandwidth, cutoff_ratio);
  ff.seed = seed;
  LockstepOptions pid = paper_options(model, plant, false, bandwidth, cutoff_ratio);
  pid.seed = seed;
  // The logs stream to disk while the runs make them (lockstep_log_streams.hpp): a stalled run,
  // and a killed or crashed one, leaves them behind up to its last flush.
  LockstepLogStreams closed_logs, pid_logs;
  if (!out.empty()) {
    std::filesystem::create_directories(out);
    std::string e = closed_logs.open(out + "/closed_loop.csv", out + "/closed_loop_bus.log");
    if (e.empty()) e = pid_logs.open(out + "/pid_only.csv", "");
    if (!e.empty()) throw std::invalid_argument("--out: " + e);
    closed_logs.attach(ff);
    pid_logs.attach(pid);
  }
  LockstepRunner a(ff);
  const PaperRunResult r = run_paper(a);
  if (const std::string e = closed_logs.close(); !e.empty()) throw std::runtime_error(e);
  LockstepRunner b(pid);
  const PaperRunResult p = run_paper(b);
  if (const std::string e = pid_logs.close(); !e.empty()) throw std::runtime_error(e);
  if (!out.empty() && plots) {
    plot_telemetry(out + "/closed_loop.csv", out + "/closed_loop.png",
                   "Closed loop in lockstep: paper trajectory (eq. 36), computed torque + PID");
    plot_telemetry(out + "/pid_only.csv", out + "/pid_only.png",
                   "Closed loop in lockstep: paper trajectory (eq. 36), PID alone");
  }
  if (json) {
    std::printf(
        "{\"trajectory\": \"paper\", \"mass_error\": %.6g, \"seed\": %llu, \"rms_error_deg\": "
        "%.6g, "
        "\"max_error_deg\": %.6g, \"rms_error_deg_pid_only\": %.6g, \"max_error_deg_pid_only\": "
        "%.6g, "
        "\"peak_torque_Nm\": %s, \"peak_link_torque_Nm\": %s, \"peak_command_Nm\": %s, "
        "\"peak_feedforward_Nm\": %s, "
        "\"paper_peak_torque_Nm\": 0.03015, \"cyclic_worst_case_pct\": %.4g, "
        "\"with_host_traffic_pct\": %.4g, "
        "\"measured_worst_cycle_pct\": %.4g, \"real_time_factor\": %.4g, "
        "\"tpdo_missed\": %llu, \"simulated_s\": %.4f, \"main_samples\": %llu, \"faults\": %llu, "
        "\"faults_pid_only\": %llu, \"control_stage_us\": {\"mean\": %.3g, \"p99\": %.3g, \"max\": "
        "%.3g}}\n",
        mass_error, static_cast<unsigned long long>(seed), r.rms_error_deg, r.max_error_deg,
        p.rms_error_deg, p.max_error_deg, json_array(r.peak_torque_Nm).c_str(),
        json_array(r.peak_link_torque_Nm).c_str(), json_array(r.peak_command_Nm).c_str(),
        json_array(r.peak_feedforward_Nm).c_str(), r.cyclic_worst_case_pct, r.with_host_traffic_pct,
        r.measured_worst_cycle_pct, r.real_time_factor,
        static_cast<unsigned long long>(r.tpdo_missed), r.simulated_s,
        static_cast<unsigned long long>(r.main_samples), static_cast<unsigned long long>(r.faults),
        static_cast<unsigned long long>(p.faults), r.control_stage_mean_us, r.control_stage_p99_us,
        r.control_stage_max_us);
  } else {
    std::printf(
        "Closed loop in lockstep, paper trajectory (eq. 36, 8 s after the approach)%s\n",
        mass_error != 0 ? fmt::format(", plant masses {:+.0f} %", mass_error * 100).c_str() : "");
    std::printf("  %-34s %12s %12s\n", "", "CT + PID", "PID alone");
    std::printf("  %-34s %12.4f %12.4f\n", "tracking error RMS (deg)", r.rms_error_deg,
                p.rms_error_deg);
    std::printf("  %-34s %12.4f %12.4f\n", "tracking error max (deg)", r.max_error_deg,
                p.max_error_deg);
    for (int i = 0; i < 3; ++i)
      std::printf("  %-34s %12.2f %12.2f\n",
                  fmt::format("peak link torque {} (N mm; paper 30.15)", i + 1).c_str(),
                  1e3 * r.peak_link_torque_Nm[static_cast<std::size_t>(i)],
                  1e3 * p.peak_link_torque_Nm[static_cast<std::size_t>(i)]);
    for (int i = 0; i < 3; ++i)
      std::printf("  %-34s %12.2f %12s\n",
                  fmt::format("peak feedforward {} (N mm, motor)", i + 1).c_str(),
                  1e3 * r.peak_feedforward_Nm[static_cast<std::size_t>(i)], "-");
    std::printf("  %-34s %12.1f %12.1f\n", "bus load: cyclic worst case (%)",
                r.cyclic_worst_case_pct, p.cyclic_worst_case_pct);
    std::printf("  %-34s %12.1f %12.1f\n", "bus load: with host traffic (%)",
                r.with_host_traffic_pct, p.with_host_traffic_pct);
    std::printf("  %-34s %12.1f %12.1f\n", "bus load: measured worst cycle (%)",
                r.measured_worst_cycle_pct, p.measured_worst_cycle_pct);
    std::printf("  %-34s %12llu %12llu\n", "TPDOs missed (collect deadline)",
                static_cast<unsigned long long>(r.tpdo_missed),
                static_cast<unsigned long long>(p.tpdo_missed));
    std::printf("  %-34s %12.2f %12.2f\n", "control stage mean (us / 1000 us)",
                r.control_stage_mean_us, p.control_stage_mean_us);
    std::printf("  %-34s %12.2f %12.2f\n", "control stage p99 (us)", r.control_stage_p99_us,
                p.control_stage_p99_us);
    std::printf("  %-34s %12.2f %12.2f\n", "control stage max (us)", r.control_stage_max_us,
                p.control_stage_max_us);
    std::printf("  %-34s %12.1f %12.1f\n", "real-time factor (sim s / wall s)", r.real_time_factor,
                p.real_time_factor);
    std::printf("  %-34s %12llu %12llu\n", "supervisor faults",
                static_cast<unsigned long long>(r.faults),
                static_cast<unsigned long long>(p.faults));
    if (!out.empty()) std::printf("  logs%s in %s\n", plots ? " and plots" : "", out.c_str());
  }
  // A closed loop that faulted did not run the trajectory: its figures are not a result.
  if (r.faults > 0) {
    std::fflush(stdout);
    std::fprintf(stderr,
                 "hip-sim: error: the closed loop faulted %llu times (first: %s); the figures "
                 "above are not a run\n",
                 static_cast<unsigned long long>(r.faults), r.first_fault.c_str());
    return 1;
  }
  return 0;
}

int run_scenario(const hip::sim::runner::Scenario& sc, const hip::model::Parameters<double>& params,
                 std::uint64_t seed, bool json) {
  hip::sim::runner::ScenarioOptions o;
  o.parameters = params;
  o.seed = seed;
  hip::sim::runner::ScenarioResult r = sc.run(o);
  r.name = std::string(sc.name);
  if (json) {
    std::printf("%s\n", hip::sim::runner::scenario_json(r).c_str());
  } else {
    std::string faults;
    for (const auto& f : r.faults) faults += (faults.empty() ? "" : ", ") + f;
    std::printf("scenario %s: %s\n  pose drift %.4f deg, recovered %s, faults [%s]\n  %s\n",
                std::string(sc.name).c_str(), std::string(sc.summary).c_str(), r.pose_drift_deg,
                r.recovered ? "yes" : "no", faults.c_str(), r.note.c_str());
  }
  std::fflush(stdout);
  if (!r.recovered) {
    std::fprintf(stderr, "hip-sim: error: scenario %s did not recover\n",
                 std::string(sc.name).c_str());
    return 1;
  }
  return 0;
}

// The uncalibrated machine: the plant starts at a pose drawn from start_seed with encoder counts 0
// there, the firmware homes (homing_run.hpp), then runs eq. 36.
int run_lockstep_homing(const hip::model::Parameters<double>& model,
                        const hip::model::HomingParameters<double>& h, std::uint64_t seed,
                        std::uint64_t start_seed, bool json) {
  using namespace hip::sim::runner;
  LockstepOptions o = paper_options(model, model, true);
  o.seed = seed;
  use_unknown_start(o, start_seed, h);
  LockstepRunner runner(o);
  const PaperRunResult r = run_paper(runner);
  const HomingFigures f = homing_figures(runner);
  if (json) {
    std::printf(
        "{\"trajectory\": \"paper\", \"unknown_start\": %llu, \"seed\": %llu, \"start_pose_rad\": "
        "[%.6g, %.6g, %.6g], "
        "\"home_error_counts\": %lld, \"home_error_counts_per_axis\": [%lld, %lld, %lld], "
        "\"homing_time_s\": %.4g, "
        "\"rms_error_deg\": %.6g, \"max_error_deg\": %.6g, \"peak_torque_Nm\": %s, "
        "\"simulated_s\": %.4f, "
        "\"main_samples\": %llu, \"faults\": %llu}\n",
        static_cast<unsigned long long>(start_seed), static_cast<unsigned long long>(seed), o.q0(0),
        o.q0(1), o.q0(2), static_cast<long long>(f.home_error_counts),
        static_cast<long long>(f.error_counts[0]), static_cast<long long>(f.error_counts[1]),
        static_cast<long long>(f.error_counts[2]), f.homing_time_s, r.rms_error_deg,
        r.max_error_deg, json_array(r.peak_torque_Nm).c_str(), r.simulated_s,
        static_cast<unsigned long long>(r.main_samples), static_cast<unsigned long long>(r.faults));
  } else {
    std::printf(
        "Uncalibrated start %llu at q = (%.4f, %.4f, %.4f) rad: homed in %.2f s, zero found within "
        "%lld counts "
        "(%lld, %lld, %lld); paper trajectory RMS %.4f deg, max %.4f deg\n",
        static_cast<unsigned long long>(start_seed), o.q0(0), o.q0(1), o.q0(2), f.homing_time_s,
        static_cast<long long>(f.home_error_counts), static_cast<long long>(f.error_counts[0]),
        static_cast<long long>(f.error_counts[1]), static_cast<long long>(f.error_counts[2]),
        r.rms_error_deg, r.max_error_deg);
  }
  if (r.faults > 0) {
    std::fflush(stdout);
    std::fprintf(stderr, "hip-sim: error: the closed loop faulted %llu times (first: %s)\n",
                 static_cast<unsigned long long>(r.faults), r.first_fault.c_str());
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "hip-sim: the hip joint's drives and plant, in lockstep with the firmware or in real time"};
  bool lockstep = false, json = false, plots = false, identify = false;
  std::uint64_t perturbation_seed = 1;
  std::string trajectory = "paper", params_file, out, bus, pose_log, scenario;
  double mass_error = 0, duration = 0, bandwidth = 0, cutoff_ratio = 0;
  std::uint64_t seed = 1, start_seed = 0;
  bool home = false;
  std::vector<int> nodes{1, 2, 3};
  app.add_flag("--lockstep", lockstep, "run the closed loop in lockstep (virtual time)");
  app.add_option("--trajectory", trajectory, "lockstep: the trajectory (paper)")
      ->check(CLI::IsMember({"paper"}));
  app.add_flag("--json", json, "lockstep: print one JSON object");
  std::string scenario_names;
  for (const auto& sc : hip::sim::runner::scenarios())
    scenario_names += (scenario_names.empty() ? "" : ", ") + std::string(sc.name);
  app.add_option("--scenario", scenario, "lockstep: a fault scenario (" + scenario_names + ")");
  app.add_option("--params", params_file, "parameter file (TOML, config/default.toml)");
  app.add_option("--mass-error", mass_error,
                 "lockstep: relative error of the plant's masses vs the model")
      ->check(hip::port::finite_in(-0.9, 5.0));
  app.add_option("--bandwidth", bandwidth,
                 "lockstep: PID bandwidth in Hz (default: the control core's)")
      ->check(hip::port::finite_in(0.1, 200.0));
  app.add_option("--derivative-cutoff", cutoff_ratio,
                 "lockstep: derivative filter cutoff / bandwidth (default: the control core's)")
      ->check(hip::port::finite_in(0.1, 100.0));
  app.add_flag("--identify", identify,
               "lockstep: identify the plant's parameters (excitation, fit, validation)");
  app.add_option("--plant-perturbation", perturbation_seed,
                 "lockstep --identify: seed of the plant's perturbation");
  app.add_option("--seed", seed, "lockstep: seed (power-up times, encoder offsets)");
  auto* unknown = app.add_option(
      "--unknown-start", start_seed,
      "the plant powers up at a pose drawn from this seed, the firmware not told the offsets "
      "(lockstep: needs --home; real time: for hip-firmware --uncalibrated)");
  app.add_flag("--home", home,
               "lockstep: home the uncalibrated machine (--unknown-start) before the trajectory");
  app.add_option("--out", out, "directory for the telemetry CSV, the candump log and plots");
  app.add_flag("--plots", plots, "render PNG plots into --out");
  app.add_option("--bus", bus, "real time: bus (udp[:GROUP:PORT], socketcan:IF, virtual:NAME)");
  app.add_option("--nodes", nodes, "real time: emulated drives")->delimiter(',');
  app.add_option("--duration", duration, "real time: seconds to run (default: until SIGINT)")
      ->check(hip::port::finite_in(0, 1e7, "0 = until SIGINT"));
  app.add_option("--pose-log", pose_log,
                 "real time: CSV of the true pose (t_mono_ns,q1,q2,q3,at_sync) at every SYNC, on "
                 "the plant's clock without SYNCs");
  int step_motor = 0;
  double step_amplitude = 0.02, step_duration = 1.0;
  app.add_option("--step-response", step_motor,
                 "lockstep: step motor 1, 2 or 3 (the others hold); rise, overshoot, settling");
  app.add_option("--amplitude", step_amplitude, "lockstep --step-response: step in rad, joint side")
      ->capture_default_str();
  app.add_option("--step-duration", step_duration,
                 "lockstep --step-response: seconds recorded after the step")
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    std::fprintf(stderr, "hip-sim: error: %s\n", e.what());
    return 2;
  }
  hip::model::Parameters<double> params;
  try {
    params = params_file.empty() ? hip::model::default_parameters<double>()
                                 : hip::model::load_parameters(params_file);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hip-sim: error: %s\n", e.what());
    return 2;
  }
  if (lockstep == !bus.empty()) {
    std::fprintf(stderr, "hip-sim: error: give exactly one of --lockstep and --bus BUS\n");
    return 2;
  }
  const hip::sim::runner::Scenario* sc = nullptr;
  if (!scenario.empty()) {
    sc = hip::sim::runner::find_scenario(scenario);
    if (sc == nullptr) {
      std::fprintf(stderr, "hip-sim: error: --scenario: unknown scenario '%s' (known: %s)\n",
                   scenario.c_str(), scenario_names.c_str());
      return 2;
    }
    if (!lockstep) {
      std::fprintf(stderr, "hip-sim: error: --scenario needs --lockstep\n");
      return 2;
    }
  }
  if (lockstep && (unknown->count() > 0) != home) {
    std::fprintf(stderr,
                 "hip-sim: error: --unknown-start SEED and --home go together (an uncalibrated "
                 "machine must home)\n");
    return 2;
  }
  if (home && !lockstep) {
    std::fprintf(stderr, "hip-sim: error: --home needs --lockstep\n");
    return 2;
  }
  hip::model::HomingParameters<double> homing;
  try {
    if (!params_file.empty()) homing = hip::model::load_homing_parameters(params_file);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hip-sim: error: %s\n", e.what());
    return 2;
  }
  if (plots && out.empty()) {
    std::fprintf(stderr, "hip-sim: error: --plots needs --out DIR\n");
    return 2;
  }
  // Output paths are checked before the run: a run is not lost to a path that cannot be written.
  if (!out.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(out, ec);
    const std::string probe = out + "/telemetry.csv";
    const std::string why = ec ? out + ": cannot create the --out folder (" + ec.message() + ")"
                               : hip::hal::check_output_path(probe, "log file");
    if (!why.empty()) {
      std::fprintf(stderr, "hip-sim: error: --out: %s\n", why.c_str());
      return 2;
    }
  }
  if (!pose_log.empty()) {
    if (const std::string why = hip::hal::check_output_path(pose_log, "pose log"); !why.empty()) {
      std::fprintf(stderr, "hip-sim: error: --pose-log: %s\n", why.c_str());
      return 2;
    }
  }
  try {
    if (step_motor != 0) {
      if (!lockstep) throw std::invalid_argument("--step-response needs --lockstep");
      const auto r =
          hip::sim::runner::run_step_response(params, step_motor, step_amplitude, step_duration);
      if (json) {
        std::printf("%s\n", hip::sim::runner::step_response_json(r).c_str());
      } else {
        const auto& m = r.metrics;
        std::printf(
            "step of motor %d by %.4g rad (lockstep): rise time (10-90 %%) %.1f ms, overshoot %.2f "
            "%%, "
            "settling (2 %%) %.1f ms%s, steady-state error %.3g rad, other motors within %.3g "
            "rad\n",
            r.axis, r.amplitude, m.rise_time_s * 1e3, m.overshoot_pct, m.settling_time_s * 1e3,
            m.settled ? "" : " (not settled)", m.steady_state_error, r.other_axes_max_deviation);
      }
      return r.faults == 0 && r.metrics.settled ? 0 : 1;
    }
    if (sc != nullptr) return run_scenario(*sc, params, seed, json);
    if (lockstep && identify)
      return hip::sim::runner::identify_command(params, perturbation_seed, seed, out, plots, json);
    if (identify) {
      std::fprintf(stderr, "hip-sim: error: --identify needs --lockstep\n");
      return 2;
    }
    if (lockstep && home) return run_lockstep_homing(params, homing, seed, start_seed, json);
    if (lockstep)
      return run_lockstep(params, mass_error, seed, out, plots, json, bandwidth, cutoff_ratio);
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    hip::sim::runner::RealtimeOptions o;
    o.bus = bus;
    o.parameters = params;
    o.nodes = nodes;
    o.duration_s = duration;
    o.out_dir = out;
    o.plots = plots;
    o.pose_log = pose_log;
    o.drive_config = hip::sim::runner::load_tuned_drive_configs(params, o.q0);  // as lockstep's
    if (unknown->count() >
        0) {  // the uncalibrated machine, for hip-firmware --uncalibrated and hipctl home
      hip::sim::runner::LockstepOptions lo;
      lo.plant_parameters = params;
      lo.plant = o.plant;
      hip::sim::runner::use_unknown_start(lo, start_seed, homing);
      o.plant = lo.plant;
      o.q0 = lo.q0;
      o.drive_config = hip::sim::runner::homing_drive_configs(params, lo.q0);
    }
    const auto r = hip::sim::runner::run_realtime(o, g_stop);
    std::printf(
        "hip-sim: %.3f s simulated on %s, %llu steps, behind real time (> %.1f ms) in %llu, worst "
        "lag %.3f ms, "
        "mean lag %.1f us, frames rx %llu tx %llu, statuswords 0x%04X 0x%04X 0x%04X, q = (%.5f, "
        "%.5f, %.5f) rad; "
        "%llu SYNCs answered (SYNC received -> TPDOs sent) median %.1f us, p99 %.1f us, max %.1f "
        "us%s\n",
        r.simulated_s, bus.c_str(), static_cast<unsigned long long>(r.steps), 1.0,
        static_cast<unsigned long long>(r.late_steps), static_cast<double>(r.worst_lag) * 1e-6,
        r.mean_lag_us, static_cast<unsigned long long>(r.frames_received),
        static_cast<unsigned long long>(r.frames_sent), r.statusword[0], r.statusword[1],
        r.statusword[2], r.q(0), r.q(1), r.q(2), static_cast<unsigned long long>(r.syncs),
        static_cast<double>(r.sync_answer_median) * 1e-3,
        static_cast<double>(r.sync_answer_p99) * 1e-3,
        static_cast<double>(r.sync_answer_max) * 1e-3,
        r.sync_answers_counted < r.syncs
            ? fmt::format(" (over the first {} SYNCs)", r.sync_answers_counted).c_str()
            : "");
    std::fflush(stdout);
    return 0;
  } catch (const hip::sim::runner::LockstepStall& e) {
    std::fprintf(stderr, "hip-sim: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hip-sim: error: %s\n", e.what());
    return 2;
  }
}
