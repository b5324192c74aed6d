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
#include "host_tools/hipctl/bus_arg.hpp"
#include "host_tools/hipctl/capture_client.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/motion_client.hpp"
#include "host_tools/hipctl/trajectory_file.hpp"
#include "sim/identify/base_parameters.hpp"
#include "sim/identify/excitation.hpp"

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

struct Run {
  std::vector<Vec3d> theta;
  std::vector<double> tau;  // the probed motor's actual torque, N m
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

}  // namespace

RigIdentifyResult run_rig_identification(const RigIdentifyOptions& o,
                                         const model::Parameters<double>& nominal,
                                         const std::string& out_dir) {
  RigIdentifyResult res;
  const identify::BaseParameters b = identify::find_base_parameters(nominal);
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
  const std::string table = out_dir + "/identify_excitation.csv";
  {
    std::ofstream t(table, std::ios::binary);
    t << identify::table_text(e, kTableStep, 1);
    if (!t) throw Failure(fmt::format("cannot write {}", table));
  }
  const auto cycles = static_cast<std::size_t>(std::lround(o.period * 1e3)) + kCaptureMargin;
  if (cycles > app::kCaptureCapacity)
    throw BadInput(
        fmt::format("identify: --period {} s needs {} captured cycles, more than the "
                    "controller's capacity of {}",
                    o.period, cycles, app::kCaptureCapacity));
  HostClient c(open_bus_or_throw(o.bus), o.bus, o.timeout);
  (void)c.fresh_status();
  upload_table(c, table, read_trajectory_file(table));
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<Run> runs;
  for (int k = 1; k <= 3; ++k) runs.push_back(capture_run(c, k, cycles, o.period));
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
  if (hi - lo < static_cast<int>(0.9e3 * o.period))
    throw Failure(fmt::format(
        "identify: the three runs agree within {:.0e} rad over {} cycles only, less than 90 % of "
        "the excitation's {:.0f}",
        kRunsAgree, std::max(0, hi - lo), 1e3 * o.period));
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
