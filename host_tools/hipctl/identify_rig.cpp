// host_tools/hipctl/identify_rig.cpp: see identify_rig.hpp.
#include "host_tools/hipctl/identify_rig.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <fstream>
#include <string_view>
#include <vector>

#include "firmware/control/mode_machine.hpp"
#include "host_tools/hipctl/bus_arg.hpp"
#include "host_tools/hipctl/capture_client.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/motion_client.hpp"
#include "host_tools/hipctl/rig_run_alignment.hpp"
#include "host_tools/hipctl/trajectory_file.hpp"
#include "sim/identify/band_limit.hpp"
#include "sim/identify/base_parameters.hpp"
#include "sim/identify/excitation.hpp"
#include "sim/identify/fit.hpp"

namespace hip::tools {
namespace {

namespace host = app::host;

constexpr double kTableStep = 0.01;  // s between table rows (the controller splines them)
// Cycles captured beyond the run's periods: the run's start after the arm, the approach (from
// where the joint stood) and the stop.
constexpr std::size_t kCaptureMargin = 1500;
// rad: the aligned runs' angles agree within this from the excitation's start to its end; before
// it the runs approach the start from different rest poses, and those cycles are left out.
constexpr double kRunsAgree = 5e-3;
constexpr std::uint8_t kFitParts = 1u << 1 | 1u << 5 | 1u << app::kCaptureTorqueActualPart;
// The commanded-torque run's parts: measured angles (1), commanded torques (4) and each cycle's
// start (5: a controller that missed ticks has a gap there).
constexpr std::uint8_t kCommandedParts = 1u << 1 | 1u << 4 | 1u << 5;
// s: the longest validation series whose capture (with kCaptureMargin) fits the controller's.
constexpr double kMaxValidationPeriod = 6.5;

void wait_mode(HostClient& c, control::Mode m, double limit_s, std::string_view what) {
  const auto t0 = std::chrono::steady_clock::now();
  while (c.status().mode != static_cast<unsigned>(m)) {
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > limit_s)
      throw Failure(fmt::format("{}: the controller is in mode {} after {:.1f} s, not {}", what,
                                c.status().mode_name(), limit_s, control::mode_name(m)));
    c.watch(0.02, nullptr);
    c.expect_answering(what, 1.0);
  }
}

// Waits until the motor angles in the status change by less than kRestChange over kRestWindow s:
// a disabled joint without a holding brake sinks under gravity until it rests, and an enable while
// it still moves finds it above the speed limit (overspeed). Failure after limit_s.
constexpr double kRestWindow = 0.1;   // s
constexpr double kRestChange = 2e-3;  // rad, a few encoder counts
void wait_at_rest(HostClient& c, double limit_s) {
  const auto t0 = std::chrono::steady_clock::now();
  std::array<double, 3> last = c.fresh_status().theta;
  for (;;) {
    c.watch(kRestWindow, nullptr);
    c.expect_answering("identify: waiting for the joint to rest", 1.0);
    const std::array<double, 3> now = c.status().theta;
    double moved = 0;
    for (std::size_t i = 0; i < 3; ++i) moved = std::max(moved, std::abs(now[i] - last[i]));
    if (moved < kRestChange) return;
    last = now;
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > limit_s)
      throw Failure(
          fmt::format("identify: the disabled joint still moves after {:.1f} s", limit_s));
  }
}

// Enables the drives (if they are not), arms the capture for `cycles`, runs the uploaded table
// and follows it to its end, then waits for the whole record. Failure naming `run` otherwise.
void run_captured(HostClient& c, std::size_t cycles, double period, const std::string& run) {
  if (c.fresh_status().mode != static_cast<unsigned>(control::Mode::kEnabled)) {
    const HostReplyInfo e = c.command(host::Command::kEnable);
    if (!e.accepted()) throw Failure(fmt::format("identify: enable: {}", e.text()));
    wait_mode(c, control::Mode::kEnabled, 3.0, "identify: enable");
  }
  (void)arm_capture(c, cycles, 1e-3 * static_cast<double>(cycles));
  const HostReplyInfo r = c.command(host::Command::kRunTrajectory, 1);
  if (!r.accepted()) throw Failure(fmt::format("identify: {}: {}", run, r.text()));
  fmt::print("identify: {}\n", run);
  follow_motion(c, "identify", 30.0 + period);
  const std::size_t got = wait_captured(c, cycles);
  if (got < cycles)
    throw Failure(
        fmt::format("identify: {}: the controller recorded {} of {} cycles", run, got, cycles));
}

RigRun capture_run(HostClient& c, int drive, std::size_t cycles, double period) {
  const HostReplyInfo d = c.command(host::Command::kDisable);
  if (!d.accepted()) throw Failure(fmt::format("identify: disable: {}", d.text()));
  wait_mode(c, control::Mode::kReady, 2.0, "identify: disable");
  set_torque_probe(c, drive);
  wait_at_rest(c, 5.0);
  run_captured(c, cycles, period,
               fmt::format("run {} of 3 (drive {}'s actual torque)", drive, drive));
  const CaptureRecord rec = fetch_capture(c, cycles, kFitParts);
  // A cycle whose TPDO1 came after the collect deadline has no actual torque (the angle is the
  // last one): such cycles are filled from their neighbours, and counted; so are the cycles the
  // controller missed (on_cycle_grid).
  RigRun captured;
  for (const app::CaptureSample& s : rec.samples) {
    const std::int16_t t = s.values[15 + static_cast<std::size_t>(drive - 1)];
    captured.theta.emplace_back(s.values[3] * host::kAngleScale, s.values[4] * host::kAngleScale,
                                s.values[5] * host::kAngleScale);
    captured.tau.push_back(t == app::kCaptureNotMeasured ? std::nan("") : t * host::kTorqueScale);
    captured.t.push_back(1e-6 * s.t_us);
  }
  std::size_t missed = 0;
  RigRun run = on_cycle_grid(captured, missed);
  std::vector<std::size_t> gaps;
  for (std::size_t i = 0; i < run.tau.size(); ++i)
    if (std::isnan(run.tau[i])) gaps.push_back(i);
  if (gaps.size() * 50 > run.tau.size())
    throw Failure(
        fmt::format("identify: run {}: drive {}'s actual torque is missing in {} of {} "
                    "cycles (late TPDOs)",
                    drive, drive, gaps.size(), run.tau.size()));
  for (const std::size_t i : gaps) {
    std::size_t lo = i, hi = i;
    while (lo > 0 && std::isnan(run.tau[lo])) --lo;
    while (hi + 1 < run.tau.size() && std::isnan(run.tau[hi])) ++hi;
    const double a = std::isnan(run.tau[lo]) ? run.tau[hi] : run.tau[lo];
    const double b = std::isnan(run.tau[hi]) ? a : run.tau[hi];
    run.tau[i] = hi == lo ? a : a + (b - a) * double(i - lo) / double(hi - lo);
  }
  run.filled = gaps.size() + missed;
  return run;
}

// One run with the commanded torques (part 4), the joint enabled before and after.
RigRun commanded_run(HostClient& c, std::size_t cycles, double period, const std::string& raw,
                     std::string_view what) {
  run_captured(c, cycles, period, fmt::format("the {} run (commanded torques)", what));
  const CaptureRecord rec = fetch_capture(c, cycles, kCommandedParts);
  RigRun run;
  for (const app::CaptureSample& s : rec.samples) {
    run.theta.emplace_back(s.values[3] * host::kAngleScale, s.values[4] * host::kAngleScale,
                           s.values[5] * host::kAngleScale);
    run.tau3.emplace_back(s.values[12] * host::kTorqueScale, s.values[13] * host::kTorqueScale,
                          s.values[14] * host::kTorqueScale);
    run.t.push_back(1e-6 * s.t_us);
  }
  // The whole capture as it came (the approach and the stop too), for a look when the fit or
  // the alignment with the plan fails.
  std::ofstream o(raw, std::ios::binary);
  o << "t,theta1,theta2,theta3,tau1,tau2,tau3,mode,deadline_miss\n";
  for (std::size_t i = 0; i < run.t.size(); ++i)
    o << fmt::format("{},{},{},{},{},{},{},{},{}\n", run.t[i], run.theta[i](0), run.theta[i](1),
                     run.theta[i](2), run.tau3[i](0), run.tau3[i](1), run.tau3[i](2),
                     rec.samples[i].mode, rec.samples[i].flags & app::kCaptureDeadlineMiss);
  if (!o) throw Failure(fmt::format("cannot write {}", raw));
  return run;
}

// e's table (`periods` periods) for the controller, as `hipctl run FILE.csv` takes it.
void write_table(const std::string& path, const identify::Excitation& e, int periods) {
  std::ofstream t(path, std::ios::binary);
  t << identify::table_text(e, kTableStep, periods);
  if (!t) throw Failure(fmt::format("cannot write {}", path));
}

void write_recording(const std::string& path, const identify::Recording& r) {
  std::ofstream o(path, std::ios::binary);
  o << "t,theta1,theta2,theta3,taum1,taum2,taum3\n";
  // Shortest round-trip digits: the file fits again (--recording) to exactly the same figures.
  for (std::size_t i = 0; i < r.t.size(); ++i)
    o << fmt::format("{},{},{},{},{},{},{}\n", r.t[i], r.theta[i](0), r.theta[i](1), r.theta[i](2),
                     r.tau[i](0), r.tau[i](1), r.tau[i](2));
  if (!o) throw Failure(fmt::format("cannot write {}", path));
}

// One commanded-torque run of e (uploaded as the controller's table) and its recording: the
// capture on the cycle grid, the excitation found by its plan.
struct CommandedRecording {
  identify::Recording recording;
  std::size_t filled = 0, at = 0, trimmed = 0;
  double plan_rms = 0;
};

CommandedRecording record_commanded(HostClient& c, const identify::Excitation& e, int periods,
                                    std::size_t cycles, double length, const std::string& raw,
                                    std::string_view what) {
  CommandedRecording x;
  const RigRun grid = on_cycle_grid(commanded_run(c, cycles, length, raw, what), x.filled);
  const std::vector<Vec3d> plan = planned_theta(e, periods);
  x.at = excitation_start(grid.theta, plan, x.plan_rms);
  x.trimmed = grid.theta.size() - plan.size();
  keep_excitation(grid.theta, grid.tau3, x.at, plan.size(), x.recording);
  return x;
}

// The validation run (commanded path): a random series (not optimised) of another period and
// seed, inside the same limits, as hip-sim --identify's; recorded like the excitation, and the
// fit judged on it too (res.validation, res.validation_condition).
void validation_run(HostClient& c, const identify::BaseParameters& b,
                    const model::Parameters<double>& nominal, identify::ExcitationSearch vs,
                    double length, const std::string& out_dir, RigIdentifyResult& res) {
  vs.period = std::min(kMaxValidationPeriod, length + 0.5);
  vs.seed += 1000;
  vs.candidates = 1;
  vs.refinements = 0;
  identify::Excitation v;
  try {
    v = identify::optimise_excitation(b, nominal, identify::ExcitationLimits{}, vs,
                                      res.validation_condition);
  } catch (const std::runtime_error& err) {
    throw Failure(fmt::format("identify: the validation series: {}", err.what()));
  }
  const std::string table = out_dir + "/identify_validation.csv";
  write_table(table, v, 1);
  upload_table(c, table, read_trajectory_file(table));
  const auto cycles = static_cast<std::size_t>(std::lround(vs.period * 1e3)) + kCaptureMargin;
  const CommandedRecording y = record_commanded(
      c, v, 1, cycles, vs.period, out_dir + "/identify_validation_capture.csv", "validation");
  res.validation = y.recording;
  write_recording(out_dir + "/identify_validation_recording.csv", res.validation);
  fmt::print(
      "identify: validation run of {:.2f} s (condition number {:.1f}), {} cycles the controller "
      "missed, filled; the joint is left enabled, holding the excitation's start pose\n",
      vs.period, res.validation_condition, y.filled);
}

// The fit takes its rows band-limited and decimated (band_limit.hpp): a recording of n cycles
// keeps about (n - 2 fs / fc) / (fs / 2.5 fc) of them, and needs 2 / 3 of a row per base parameter
// (fit.cpp). Counted as the fit will, before anything is sent: a run too short is bad input.
void check_fit_length(const identify::BaseParameters& b, const RigIdentifyOptions& o) {
  const auto n = static_cast<std::size_t>(std::lround(o.period * o.periods * 1e3));
  std::vector<double> t(n);
  for (std::size_t i = 0; i < n; ++i) t[i] = 1e-3 * static_cast<double>(i);
  const auto rows = static_cast<Eigen::Index>(3 * n);
  std::size_t kept = 0;
  try {
    kept = identify::band_limit(Eigen::MatrixXd::Zero(rows, 1), Eigen::VectorXd::Zero(rows), t,
                                identify::FitOptions{}.bandwidth_hz)
               .t.size();
  } catch (const std::invalid_argument&) {  // shorter than the filter's window: none kept
  }
  if (3 * kept < 2 * static_cast<std::size_t>(b.rank))
    throw BadInput(fmt::format(
        "identify: --period {} s x --periods {}: {:.1f} s of excitation leave the fit {} "
        "band-limited samples, too few for {} base parameters (it needs {}): a longer period or "
        "more periods",
        o.period, o.periods, o.period * o.periods, kept, b.rank, (2 * b.rank + 2) / 3));
}

}  // namespace

RigIdentifyResult run_rig_identification(const RigIdentifyOptions& o,
                                         const model::Parameters<double>& nominal,
                                         const std::string& out_dir) {
  RigIdentifyResult res;
  if (o.torque == RigTorqueSource::kActual && !nominal.brake.fitted)
    throw BadInput(
        "identify: --torque actual disables the drives between its three runs, and the nominal "
        "parameters have no holding brake ([brake] fitted = false): the joint would drop. Use "
        "--torque commanded, or --params with the rig's brakes");
  const identify::BaseParameters b = identify::find_base_parameters(nominal);
  check_fit_length(b, o);
  identify::ExcitationSearch search;
  search.period = o.period;
  search.harmonics = o.harmonics;
  search.seed = o.seed;
  identify::Excitation e;
  try {
    e = identify::optimise_excitation(b, nominal, identify::ExcitationLimits{}, search,
                                      res.condition);
  } catch (const std::runtime_error& err) {
    throw BadInput(
        fmt::format("identify: --period {} --harmonics {}: {}", o.period, o.harmonics, err.what()));
  }
  fmt::print("identify: excitation {:.2f} s, {} harmonics, condition number {:.1f}\n", o.period,
             o.harmonics, res.condition);
  if (o.periods > 1) fmt::print("identify: {} periods in each run\n", o.periods);
  const std::string table = out_dir + "/identify_excitation.csv";
  write_table(table, e, o.periods);
  const double length = o.period * o.periods;  // s of excitation in one run
  const auto cycles = static_cast<std::size_t>(std::lround(length * 1e3)) + kCaptureMargin;
  if (cycles > app::kCaptureCapacity)
    throw BadInput(
        fmt::format("identify: --period {} s x --periods {} needs {} captured cycles, more than "
                    "the controller's capacity of {}",
                    o.period, o.periods, cycles, app::kCaptureCapacity));
  HostClient c(open_bus_or_throw(o.bus), o.bus, o.timeout);
  (void)c.fresh_status();
  upload_table(c, table, read_trajectory_file(table));
  const auto t0 = std::chrono::steady_clock::now();
  if (o.torque == RigTorqueSource::kCommanded) {
    const CommandedRecording x = record_commanded(c, e, o.periods, cycles, length,
                                                  out_dir + "/identify_capture.csv", "excitation");
    res.fetch_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    res.recording = x.recording;
    res.filled = x.filled;
    res.plan_rms = x.plan_rms;
    res.shifts[0] = static_cast<int>(x.at);
    res.trimmed = x.trimmed;
    write_recording(out_dir + "/identify_recording.csv", res.recording);
    fmt::print(
        "identify: 1 run of {} cycles, the excitation's {} from cycle {} (the run's angles differ "
        "from the planned ones by {:.2e} rad RMS); {} cycles the controller missed, filled; {:.1f} "
        "s from the run's start to the fetch's end\n",
        cycles, res.recording.t.size(), res.shifts[0], res.plan_rms, res.filled, res.fetch_s);
    validation_run(c, b, nominal, search, length, out_dir, res);
    return res;
  }
  std::vector<RigRun> runs;
  for (int k = 1; k <= 3; ++k) runs.push_back(capture_run(c, k, cycles, length));
  (void)c.command(host::Command::kDisable);
  wait_mode(c, control::Mode::kReady, 2.0, "identify: disable");
  set_torque_probe(c, 0);
  res.fetch_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // RigRun 0's sample i is run k's i + shifts[k]; lo..hi is where all three have it.
  int lo = 0, hi = static_cast<int>(runs[0].theta.size());
  for (int k = 0; k < 3; ++k) {
    const RigRun& r = runs[static_cast<std::size_t>(k)];
    res.shifts[k] = align(runs[0], r);
    lo = std::max(lo, -res.shifts[k]);
    hi = std::min(hi, static_cast<int>(r.theta.size()) - res.shifts[k]);
  }
  // The approaches differ (each run starts where the joint rested), the excitations agree: the
  // recording is the stretch after the last disagreement in the first half, before the first
  // in the second half.
  auto spread = [&](int i) {
    Vec3d mean = Vec3d::Zero();
    for (int k = 0; k < 3; ++k)
      mean += runs[static_cast<std::size_t>(k)].theta[static_cast<std::size_t>(i + res.shifts[k])];
    mean /= 3.0;
    double s = 0;
    for (int k = 0; k < 3; ++k)
      s = std::max(
          s, (runs[static_cast<std::size_t>(k)].theta[static_cast<std::size_t>(i + res.shifts[k])] -
              mean)
                 .cwiseAbs()
                 .maxCoeff());
    return s;
  };
  const int mid = (lo + hi) / 2;
  int first = lo, last = hi;
  for (int i = lo; i < mid; ++i)
    if (spread(i) > kRunsAgree) first = i + 1;
  for (int i = hi - 1; i >= mid; --i)
    if (spread(i) > kRunsAgree) last = i;
  res.trimmed = static_cast<std::size_t>((first - lo) + (hi - last));
  lo = first;
  hi = last;
  if (hi - lo < static_cast<int>(0.9e3 * length))
    throw Failure(fmt::format(
        "identify: the three runs agree within {:.0e} rad over {} cycles only, less than 90 % of "
        "the excitation's {:.0f}",
        kRunsAgree, std::max(0, hi - lo), 1e3 * length));
  double sq = 0;
  std::vector<Vec3d> mean_theta, tau3;
  for (int i = lo; i < hi; ++i) {
    Vec3d mean = Vec3d::Zero();
    Vec3d tau = Vec3d::Zero();
    for (int k = 0; k < 3; ++k) {
      const auto j = static_cast<std::size_t>(i + res.shifts[k]);
      mean += runs[static_cast<std::size_t>(k)].theta[j] / 3.0;
      tau(k) = runs[static_cast<std::size_t>(k)].tau[j];
    }
    for (int k = 0; k < 3; ++k)
      sq += (runs[static_cast<std::size_t>(k)].theta[static_cast<std::size_t>(i + res.shifts[k])] -
             mean)
                .squaredNorm();
    mean_theta.push_back(mean);
    tau3.push_back(tau);
  }
  // Of the stretch where the runs agree, the excitation itself (the rest before and after it,
  // where the joint stands still, says nothing of inertia and much of stiction).
  const std::vector<Vec3d> plan = planned_theta(e, o.periods);
  const std::size_t at = excitation_start(mean_theta, plan, res.plan_rms);
  res.trimmed += mean_theta.size() - plan.size();
  keep_excitation(mean_theta, tau3, at, plan.size(), res.recording);
  res.repeat_rms = std::sqrt(sq / std::max(1, 9 * (hi - lo)));
  for (const RigRun& r : runs) res.filled += r.filled;
  write_recording(out_dir + "/identify_recording.csv", res.recording);
  fmt::print(
      "identify: 3 runs of {} cycles, aligned by {}, {}, {} cycles, {} kept (the excitation; {} "
      "left out: where the runs differ by more than {:.0e} rad, and the rest around the "
      "excitation); the runs' angles differ from their mean by "
      "{:.2e} rad RMS, from the planned ones by {:.2e}; {} cycles without the actual torque (late "
      "TPDOs, or missed by the controller: filled); {:.1f} s from the first run to the last "
      "fetch\n",
      cycles, res.shifts[0], res.shifts[1], res.shifts[2], res.recording.t.size(), res.trimmed,
      kRunsAgree, res.repeat_rms, res.plan_rms, res.filled, res.fetch_s);
  return res;
}

}  // namespace hip::tools
