// host_tools/hipctl/identify_rig.cpp: see identify_rig.hpp.
#include "host_tools/hipctl/identify_rig.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <vector>

#include "firmware/control/mode_machine.hpp"
#include "firmware/model/kinematics.hpp"
#include "host_tools/hipctl/bus_arg.hpp"
#include "host_tools/hipctl/capture_client.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/motion_client.hpp"
#include "host_tools/hipctl/trajectory_file.hpp"
#include "sim/identify/band_limit.hpp"
#include "sim/identify/base_parameters.hpp"
#include "sim/identify/excitation.hpp"
#include "sim/identify/fit.hpp"

namespace hip::tools {
namespace {

namespace host = app::host;
using identify::Vec3d;

constexpr double kTableStep = 0.01;  // s between table rows (the controller splines them)
// Cycles captured beyond one period: the run's start after the arm, the approach (from where the
// disabled joint came to rest) and the stop.
constexpr std::size_t kCaptureMargin = 1500;
constexpr int kMaxShift = 1000;  // cycles: how far two runs' starts may differ
// rad: the aligned runs' angles agree within this from the excitation's start to its end; before
// it the runs approach the start from different rest poses, and those cycles are left out.
constexpr double kRunsAgree = 5e-3;
constexpr std::uint8_t kFitParts = 1u << 1 | 1u << app::kCaptureTorqueActualPart;
// The commanded-torque run's parts: measured angles (1), commanded torques (4) and each cycle's
// start (5: a controller that missed ticks has a gap there).
constexpr std::uint8_t kCommandedParts = 1u << 1 | 1u << 4 | 1u << 5;
// rad RMS: the captured period's motor angles agree with the excitation's planned ones within
// this (the tracking error is hundredths of a degree); more, and the capture is not the excitation.
constexpr double kPlanAgree = 5e-3;

struct Run {
  std::vector<Vec3d> theta;
  std::vector<double> tau;  // the probed motor's actual torque, N m
  std::vector<Vec3d> tau3;  // the commanded run's three motor torques, N m
  std::vector<double> t;    // s, each sample's cycle start since the first's (commanded run)
  std::size_t filled = 0;   // cycles without it (filled from their neighbours)
};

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

Run capture_run(HostClient& c, int drive, std::size_t cycles, double period) {
  const HostReplyInfo d = c.command(host::Command::kDisable);
  if (!d.accepted()) throw Failure(fmt::format("identify: disable: {}", d.text()));
  wait_mode(c, control::Mode::kReady, 2.0, "identify: disable");
  set_torque_probe(c, drive);
  wait_at_rest(c, 5.0);
  const HostReplyInfo e = c.command(host::Command::kEnable);
  if (!e.accepted()) throw Failure(fmt::format("identify: enable: {}", e.text()));
  wait_mode(c, control::Mode::kEnabled, 3.0, "identify: enable");
  (void)arm_capture(c, cycles, 1e-3 * static_cast<double>(cycles));
  const HostReplyInfo r = c.command(host::Command::kRunTrajectory, 1);
  if (!r.accepted()) throw Failure(fmt::format("identify: run the excitation: {}", r.text()));
  fmt::print("identify: run {} of 3 (drive {}'s actual torque)\n", drive, drive);
  follow_motion(c, "identify", 30.0 + period);
  const std::size_t got = wait_captured(c, cycles);
  if (got < cycles)
    throw Failure(fmt::format("identify: run {}: the controller recorded {} of {} cycles", drive,
                              got, cycles));
  const CaptureRecord rec = fetch_capture(c, cycles, kFitParts);
  // A cycle whose TPDO1 came after the collect deadline has no actual torque (the angle is the
  // last one): such cycles are filled from their neighbours, and counted.
  Run run;
  std::vector<std::size_t> gaps;
  for (const app::CaptureSample& s : rec.samples) {
    const std::int16_t t = s.values[15 + static_cast<std::size_t>(drive - 1)];
    if (t == app::kCaptureNotMeasured) gaps.push_back(run.tau.size());
    run.theta.emplace_back(s.values[3] * host::kAngleScale, s.values[4] * host::kAngleScale,
                           s.values[5] * host::kAngleScale);
    run.tau.push_back(t == app::kCaptureNotMeasured ? std::nan("") : t * host::kTorqueScale);
  }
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
  run.filled = gaps.size();
  return run;
}

// The excitation's planned motor angles, one per cycle over one period.
std::vector<Vec3d> planned_theta(const identify::Excitation& e, int periods) {
  std::vector<Vec3d> plan;
  const auto n = static_cast<std::size_t>(std::lround(e.period * periods * 1e3));
  for (std::size_t i = 0; i < n; ++i) {
    Vec3d q, qd, qdd;
    e.sample(1e-3 * static_cast<double>(i), q, qd, qdd);
    const model::IkResult<double> ik = model::inverse_kinematics<double>(q);
    if (ik.status != model::KinStatus::kOk)
      throw Failure(fmt::format("identify: the excitation leaves the kinematics' reach at {:.3f} s",
                                1e-3 * static_cast<double>(i)));
    plan.push_back(ik.theta);
  }
  return plan;
}

// One run with the commanded torques (part 4), the joint enabled before and after.
Run commanded_run(HostClient& c, std::size_t cycles, double period, const std::string& raw) {
  if (c.fresh_status().mode != static_cast<unsigned>(control::Mode::kEnabled)) {
    const HostReplyInfo e = c.command(host::Command::kEnable);
    if (!e.accepted()) throw Failure(fmt::format("identify: enable: {}", e.text()));
    wait_mode(c, control::Mode::kEnabled, 3.0, "identify: enable");
  }
  (void)arm_capture(c, cycles, 1e-3 * static_cast<double>(cycles));
  const HostReplyInfo r = c.command(host::Command::kRunTrajectory, 1);
  if (!r.accepted()) throw Failure(fmt::format("identify: run the excitation: {}", r.text()));
  fmt::print("identify: the excitation run (commanded torques)\n");
  follow_motion(c, "identify", 30.0 + period);
  const std::size_t got = wait_captured(c, cycles);
  if (got < cycles)
    throw Failure(fmt::format("identify: the controller recorded {} of {} cycles", got, cycles));
  const CaptureRecord rec = fetch_capture(c, cycles, kCommandedParts);
  Run run;
  for (const app::CaptureSample& s : rec.samples) {
    run.theta.emplace_back(s.values[3] * host::kAngleScale, s.values[4] * host::kAngleScale,
                           s.values[5] * host::kAngleScale);
    run.tau.push_back(0);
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

// The capture on the controller's cycle grid. A controller process that missed ticks (a late
// wake-up on a loaded host) records nothing for them, and its next sample starts late: each
// sample's cycle is its start rounded to the period, and the cycles between two samples are
// filled, the angles linearly and the torque held (the drives held the last command meanwhile:
// that is the torque the motors gave). Gaps over kMaxFill cycles are a stalled run: Failure.
Run on_cycle_grid(const Run& run, std::size_t& filled) {
  constexpr std::int64_t kMaxFill = 10;
  Run g;
  std::int64_t prev = -1;
  for (std::size_t i = 0; i < run.t.size(); ++i) {
    std::int64_t k = std::llround(run.t[i] * 1e3);
    if (k <= prev) k = prev + 1;  // a late cycle's start rounded onto the next one's
    if (prev >= 0 && k - prev - 1 > kMaxFill)
      throw Failure(fmt::format(
          "identify: the controller missed {} cycles during the run (at {:.3f} s of the capture): "
          "a stall; run it again",
          k - prev - 1, run.t[i]));
    for (std::int64_t m = prev + 1; prev >= 0 && m < k; ++m) {
      const double w = double(m - prev) / double(k - prev);
      g.theta.push_back(run.theta[i - 1] + w * (run.theta[i] - run.theta[i - 1]));
      g.tau3.push_back(run.tau3[i - 1]);
      ++filled;
    }
    g.theta.push_back(run.theta[i]);
    g.tau3.push_back(run.tau3[i]);
    prev = k;
  }
  g.tau.assign(g.theta.size(), 0.0);
  return g;
}

// The recording of the commanded run: the stretch whose angles are nearest the plan.
void commanded_recording(const Run& captured, const std::vector<Vec3d>& plan,
                         RigIdentifyResult& res) {
  const Run run = on_cycle_grid(captured, res.filled);
  const std::size_t n = plan.size();
  double best = std::numeric_limits<double>::infinity();
  std::size_t at = 0;
  for (std::size_t d = 0; d + n <= run.theta.size(); ++d) {
    double sq = 0;
    for (std::size_t i = 0; i < n && sq < best; ++i)
      sq += (run.theta[d + i] - plan[i]).squaredNorm();
    if (sq < best) {
      best = sq;
      at = d;
    }
  }
  res.repeat_rms = std::sqrt(best / static_cast<double>(3 * n));
  if (!(res.repeat_rms <= kPlanAgree))
    throw Failure(fmt::format(
        "identify: no stretch of the capture follows the excitation: the nearest differs from the "
        "planned motor angles by {:.2e} rad RMS (more than {:.0e})",
        res.repeat_rms, kPlanAgree));
  res.shifts[0] = static_cast<int>(at);
  res.trimmed = run.theta.size() - n;
  for (std::size_t i = 0; i < n; ++i) {
    res.recording.t.push_back(1e-3 * static_cast<double>(i));
    res.recording.theta.push_back(run.theta[at + i]);
    res.recording.tau.push_back(run.tau3[at + i]);
  }
}

// The shift d (cycles) with run b's sample i + d nearest run a's sample i, over the overlap.
int align(const Run& a, const Run& b) {
  int best = 0;
  double best_err = std::numeric_limits<double>::infinity();
  const int n = static_cast<int>(a.theta.size());
  for (int d = -kMaxShift; d <= kMaxShift; ++d) {
    double err = 0;
    int count = 0;
    for (int i = std::max(0, -d); i < n && i + d < static_cast<int>(b.theta.size()); ++i, ++count)
      err += (a.theta[static_cast<std::size_t>(i)] - b.theta[static_cast<std::size_t>(i + d)])
                 .squaredNorm();
    if (count > n / 2 && err / count < best_err) {
      best_err = err / count;
      best = d;
    }
  }
  return best;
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
  {
    std::ofstream t(table, std::ios::binary);
    t << identify::table_text(e, kTableStep, o.periods);
    if (!t) throw Failure(fmt::format("cannot write {}", table));
  }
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
    const Run run = commanded_run(c, cycles, length, out_dir + "/identify_capture.csv");
    res.fetch_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    commanded_recording(run, planned_theta(e, o.periods), res);
    write_recording(out_dir + "/identify_recording.csv", res.recording);
    fmt::print(
        "identify: 1 run of {} cycles, the excitation's {} from cycle {} (the run's angles differ "
        "from the planned ones by {:.2e} rad RMS); {} cycles the controller missed, filled; {:.1f} "
        "s from the run's start to the fetch's end; the joint is left enabled, holding the "
        "excitation's start pose\n",
        cycles, res.recording.t.size(), res.shifts[0], res.repeat_rms, res.filled, res.fetch_s);
    return res;
  }
  std::vector<Run> runs;
  for (int k = 1; k <= 3; ++k) runs.push_back(capture_run(c, k, cycles, length));
  (void)c.command(host::Command::kDisable);
  wait_mode(c, control::Mode::kReady, 2.0, "identify: disable");
  set_torque_probe(c, 0);
  res.fetch_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  int lo = 0, hi = static_cast<int>(cycles);
  for (int k = 0; k < 3; ++k) {
    res.shifts[k] = align(runs[0], runs[static_cast<std::size_t>(k)]);
    lo = std::max(lo, -res.shifts[k]);
    hi = std::min(hi, static_cast<int>(cycles) - res.shifts[k]);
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
    res.recording.t.push_back(1e-3 * (i - lo));
    res.recording.theta.push_back(mean);
    res.recording.tau.push_back(tau);
  }
  res.repeat_rms = std::sqrt(sq / std::max(1, 9 * (hi - lo)));
  for (const Run& r : runs) res.filled += r.filled;
  write_recording(out_dir + "/identify_recording.csv", res.recording);
  fmt::print(
      "identify: 3 runs of {} cycles, aligned by {}, {}, {} cycles, {} kept ({} where the runs "
      "differ by more than {:.0e} rad: the approaches); the runs' angles differ from their mean by "
      "{:.2e} rad RMS; {} cycles without the actual torque (late TPDOs, filled); {:.1f} s from the "
      "first run to the last fetch\n",
      cycles, res.shifts[0], res.shifts[1], res.shifts[2], res.recording.t.size(), res.trimmed,
      kRunsAgree, res.repeat_rms, res.filled, res.fetch_s);
  return res;
}

}  // namespace hip::tools
