// host_tools/hipctl/motion_commands.cpp: `hipctl move --to ALPHA,BETA,GAMMA [--deg] [--time S]`
// and `hipctl run paper|FILE.csv`: start a motion with HostMove / HostCommand(run trajectory),
// follow it on the status frames (progress every 0.5 s) until the controller leaves `moving`,
// then print a tracking summary (largest tracking error, final pose, time taken). A target
// outside the protocol's range or refused as outside the workspace / inside the singularity
// margin, and a --time the controller's limits do not allow, are bad input (exit 2).
//
// run FILE.csv: the file is checked here first (malformed: FILE:LINE:COL; more rows than the
// controller's 1024-row table; a pose outside the workspace), then uploaded with the host
// protocol's table messages (HostCommand table begin, HostTableTime + HostTablePose per row,
// paced at one frame per millisecond so the upload adds no more bus load than the status
// frames, HostCommand table finish: the controller re-checks and names the row it refuses), then
// played (HostCommand run trajectory, arg 1).
#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "firmware/app/host_protocol.hpp"
#include "firmware/control/default_config.hpp"
#include "firmware/control/mode_machine.hpp"
#include "firmware/control/trajectory_quintic.hpp"
#include "firmware/control/trajectory_table.hpp"
#include "firmware/model/default_parameters.hpp"
#include "firmware/model/workspace.hpp"
#include "firmware/port/linux/cli_checks.hpp"
#include "host_tools/hipctl/bus_arg.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/commands.hpp"
#include "host_tools/hipctl/host_client.hpp"
#include "host_tools/hipctl/motion_client.hpp"
#include "host_tools/hipctl/parse.hpp"
#include "host_tools/hipctl/trajectory_file.hpp"

namespace hip::tools {

namespace {

namespace host = app::host;
constexpr double kDeg = 180.0 / M_PI;
// The pose fields, named at compile time (a name the table lacks fails the build).
constexpr const host::Signal* kMovePose[3] = {&host::signal(host::id::kMove, "alpha"),
                                              &host::signal(host::id::kMove, "beta"),
                                              &host::signal(host::id::kMove, "gamma")};
constexpr const host::Signal* kTablePose[3] = {&host::signal(host::id::kTablePose, "alpha"),
                                               &host::signal(host::id::kTablePose, "beta"),
                                               &host::signal(host::id::kTablePose, "gamma")};

void throw_refusal(std::string_view what, const HostReplyInfo& r) {
  using R = host::RefusalReason;
  const std::string msg = fmt::format("{}: {}", what, r.text());
  if (r.result == R::kOutOfWorkspace || r.result == R::kNearSingularity ||
      r.result == R::kOutOfRange)
    throw BadInput(msg);
  throw Failure(msg);
}

// Follows a motion until the controller is no longer moving; prints progress and the summary.
// A controller that stops sending status frames for the client's timeout ends it (exit 1).
void follow(HostClient& c, std::string_view what, double limit_s,
            const std::vector<double>* target) {
  const auto t_start = std::chrono::steady_clock::now();
  double max_err = 0;
  bool moving_seen = false;
  double last_print = -1;
  double elapsed = 0;
  const double step = 0.05;
  bool done = false;
  while (!done && elapsed < limit_s) {
    c.watch(step, [&](unsigned bit) {
      const ControllerStatus& s = c.status();
      if (bit == 2) max_err = std::max(max_err, s.tracking_error);
      if (bit == 1) {
        if (s.mode == static_cast<unsigned>(control::Mode::kMoving))
          moving_seen = true;
        else if (moving_seen || elapsed > 0.3)
          done = true;
      }
      return !done;
    });
    elapsed += step;
    c.expect_answering(what, c.timeout());
    if (elapsed - last_print >= 0.5) {
      const ControllerStatus& s = c.status();
      fmt::print("  t {:5.2f} s  q {:7.2f} {:7.2f} {:7.2f} deg  tracking error {:.3f} deg\n",
                 s.progress, s.q[0] * kDeg, s.q[1] * kDeg, s.q[2] * kDeg, s.tracking_error * kDeg);
      std::fflush(stdout);
      last_print = elapsed;
    }
  }
  const ControllerStatus& s = c.status();
  if (!done)
    throw Failure(
        fmt::format("motion still running after {:.0f} s (mode {})", limit_s, s.mode_name()));
  const double took =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  std::string summary = fmt::format(
      "done in {:.2f} s: mode {}, max tracking error {:.3f} deg, final q {:.2f} {:.2f} {:.2f} deg",
      took, s.mode_name(), max_err * kDeg, s.q[0] * kDeg, s.q[1] * kDeg, s.q[2] * kDeg);
  if (target) {
    double e = 0;
    for (int i = 0; i < 3; ++i) e = std::max(e, std::abs((*target)[i] - s.q[i]));
    summary += fmt::format(", final error {:.3f} deg", e * kDeg);
  }
  fmt::print("{}\n", summary);
  if (s.mode == static_cast<unsigned>(control::Mode::kFault))
    throw Failure(fmt::format("motion ended in fault: {}", s.fault_name()));
}

void run_move(const std::string& spec, const std::vector<std::string>& to, bool deg, double time,
              double timeout) {
  auto q = parse_triple("--to", to);
  const host::Message& m = *host::find_message(host::id::kMove);
  // The move duration command's arg: ms (host_protocol.hpp).
  const host::Signal& dur = host::signal(host::id::kCommand, "arg");
  const double max_s = dur.max * 1e-3;
  if (!(time >= 0 && time <= max_s)) {
    throw BadInput(fmt::format("--time {}: expected 0 (shortest) or up to {:g} s", time, max_s));
  }
  if (std::abs(time * 1e3 - std::nearbyint(time * 1e3)) > 1e-6) {
    throw BadInput(
        fmt::format("--time {}: the host protocol carries the duration in 0.001 s steps", time));
  }
  std::vector<double> target(3);
  for (int i = 0; i < 3; ++i) {
    target[i] = deg ? q[i] / kDeg : q[i];
    const host::Signal& s = *kMovePose[i];
    if (target[i] < s.min || target[i] > s.max) {
      throw BadInput(fmt::format("--to: {} = {} rad is outside the protocol's range {}..{} rad",
                                 s.name, target[i], s.min, s.max));
    }
  }
  HostClient c(open_bus_or_throw(spec), spec, timeout);
  hal::CanFrame f = host::make_frame(m);
  for (int i = 0; i < 3; ++i) host::write_physical(f, *kMovePose[i], target[i]);
  if (time > 0) {
    const HostReplyInfo d = c.command(host::Command::kMoveDuration,
                                      static_cast<std::uint16_t>(std::nearbyint(time * 1e3)));
    if (!d.accepted()) throw_refusal("move duration", d);
  }
  const HostReplyInfo r = c.request(f, "move");
  if (!r.accepted() &&
      (r.detail & 0xFF) == static_cast<unsigned>(control::Refusal::kDurationTooShort)) {
    throw BadInput(fmt::format(
        "move: --time {:g} s is too short for the controller's velocity and acceleration "
        "limits (omit --time for the shortest move)",
        time));
  }
  if (!r.accepted()) throw_refusal("move", r);
  fmt::print("move to {:.2f} {:.2f} {:.2f} deg{}: accepted\n", target[0] * kDeg, target[1] * kDeg,
             target[2] * kDeg, time > 0 ? fmt::format(" in {:g} s", time) : std::string());
  follow(c, "move", 30.0, &target);
}

// The checks the controller will make, done first so the error names the file's line and column.
void check_for_upload(const std::string& path, const QTrajectoryFile& file) {
  const auto& rows = file.raw();
  if (rows.size() > host::kTableRows) {
    throw BadInput(fmt::format("{}:{}: row {}: the controller's trajectory table holds {} rows",
                               path, rows[host::kTableRows].line, host::kTableRows + 1,
                               host::kTableRows));
  }
  const model::WorkspaceLimits<double> w{};
  const double lo[3] = {w.alpha_min, w.beta_min, w.gamma_min},
               hi[3] = {w.alpha_max, w.beta_max, w.gamma_max};
  const char* names[3] = {"alpha", "beta", "gamma"};
  for (const auto& r : rows) {
    for (int i = 0; i < 3; ++i) {
      if (r.q[i] < lo[i] || r.q[i] > hi[i]) {
        throw BadInput(
            fmt::format("{}:{}:{}: {} {:.2f} deg is outside the workspace {:.0f}..{:.0f} deg", path,
                        r.line, r.column[static_cast<std::size_t>(i) + 1], names[i], r.q[i] * kDeg,
                        lo[i] * kDeg, hi[i] * kDeg));
      }
    }
  }
  const double span = rows.back().t - rows.front().t;
  const host::Signal& ts = host::signal(host::id::kTableTime, "t");
  if (span > ts.max)
    throw BadInput(fmt::format("{}: {:.1f} s long, the host protocol carries up to {:g} s", path,
                               span, ts.max));
}

// The table is played as it is (firmware/control/trajectory_table.hpp's natural spline) and the
// controller's smooth stop follows it: a table that ends moving passes its last row by about half
// the end rate times the stop's duration. It is played, and the user is told by how much (after
// the controller has accepted it, so that a refusal stays one line).
void warn_if_ending_in_motion(const std::string& path, const QTrajectoryFile& file) {
  const char* names[3] = {"alpha", "beta", "gamma"};
  const control::TrajectorySample<double> end = file.sample(file.t_end());
  if (end.qdot.cwiseAbs().maxCoeff() <= 1e-3) return;
  int axis = 0;
  end.qdot.cwiseAbs().maxCoeff(&axis);
  control::QuinticSegment<double> stop;
  const control::MotionLimits<double> lim =
      control::default_controller_config(model::default_parameters<double>()).motion;
  const bool planned = control::plan_stop(end, lim, stop).status == control::PlanStatus::kOk;
  fmt::print(
      stderr,
      "hipctl: warning: {}:{}: the table ends moving ({} at {:.3f} rad/s); the controller's stop "
      "after it "
      "passes the last row by {}; end the table at rest (repeat its last row) to end on it\n",
      path, file.raw().back().line, names[axis], end.qdot[axis],
      planned ? fmt::format("{:.4f} rad",
                            (stop.sample(stop.duration()).q - end.q).cwiseAbs().maxCoeff())
              : std::string("more than the motion limits allow to plan"));
}

void upload(HostClient& c, const std::string& path, const QTrajectoryFile& file) {
  const auto& rows = file.raw();
  const auto n = static_cast<std::uint16_t>(rows.size());
  const HostReplyInfo b = c.command(host::Command::kTableBegin, n);
  if (!b.accepted()) throw Failure(fmt::format("run {}: table upload begin: {}", path, b.text()));
  const host::Message& mt = *host::find_message(host::id::kTableTime);
  const host::Message& mp = *host::find_message(host::id::kTablePose);
  const auto t0 = std::chrono::steady_clock::now();
  auto next = t0;
  auto paced_send = [&](const hal::CanFrame& f) {
    next += std::chrono::milliseconds(1);
    const double left =
        std::chrono::duration<double>(next - std::chrono::steady_clock::now()).count();
    if (left > 0) c.watch(left, nullptr);
    c.send(f);
  };
  for (std::uint16_t k = 0; k < n; ++k) {
    hal::CanFrame ft = host::make_frame(mt);
    host::write_raw(ft, host::signal(host::id::kTableTime, "row"), k);
    host::write_physical(ft, host::signal(host::id::kTableTime, "t"), rows[k].t - rows[0].t);
    paced_send(ft);
    hal::CanFrame fp = host::make_frame(mp);
    host::write_raw(fp, host::signal(host::id::kTablePose, "row"), k);
    for (int i = 0; i < 3; ++i) host::write_physical(fp, *kTablePose[i], rows[k].q[i]);
    paced_send(fp);
  }
  const HostReplyInfo r = c.command(host::Command::kTableFinish, n);
  if (!r.accepted()) {
    const auto st = static_cast<control::TableStatus>(r.detail & 0xFF);
    const unsigned row = r.detail >> 16;
    const std::string where = row >= 1 && row <= rows.size()
                                  ? fmt::format("{}:{}: row {}", path, rows[row - 1].line, row)
                                  : fmt::format("{}", path);
    const std::string msg =
        fmt::format("{}: the controller refused the table: {} ({})", where,
                    control::table_status_name(st), host::refusal_name(r.result));
    if (r.result == host::RefusalReason::kOutOfWorkspace ||
        r.result == host::RefusalReason::kOutOfRange)
      throw BadInput(msg);
    throw Failure(msg);
  }
  fmt::print("uploaded {} rows ({:.2f} s of trajectory) in {:.2f} s\n", n,
             rows.back().t - rows.front().t,
             std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
}

void run_run(const std::string& spec, const std::string& what, double timeout) {
  const bool paper = what == "paper";
  std::unique_ptr<QTrajectoryFile> file;
  if (!paper) {
    file =
        std::make_unique<QTrajectoryFile>(read_trajectory_file(what));  // BadInput: FILE:LINE:COL
    check_for_upload(what, *file);
  }
  HostClient c(open_bus_or_throw(spec), spec, timeout);
  if (file) upload(c, what, *file);
  const HostReplyInfo r = c.command(host::Command::kRunTrajectory, paper ? 0 : 1);
  const std::string name = paper ? std::string("paper") : what;
  if (!r.accepted()) throw_refusal(fmt::format("run {}", name), r);
  fmt::print("run {}: accepted\n", paper ? std::string("paper (eq. 36)") : what);
  if (file) warn_if_ending_in_motion(what, *file);
  follow(c, "run", paper ? 60.0 : 30.0 + file->t_end(), nullptr);
}

}  // namespace

void add_motion_commands(CLI::App& app) {
  struct MoveArgs {
    std::string bus = kDefaultBus;
    std::vector<std::string> to;
    bool deg = false;
    double time = 0;
    double timeout = 0.5;
  };
  auto a = std::make_shared<MoveArgs>();
  auto* move =
      app.add_subcommand("move", "minimum-jerk move of the platform to q = (alpha, beta, gamma)");
  move->add_option("--bus", a->bus, kBusHelp)->capture_default_str();
  move->add_option("--to", a->to, "ALPHA,BETA,GAMMA (rad, or deg with --deg)")
      ->required()
      ->expected(1, 3);
  move->add_flag("--deg", a->deg, "--to is in degrees");
  move->add_option(
          "--time", a->time,
          "duration in s (0.001 s steps, up to 65.535 s); 0 = the shortest the limits allow")
      ->capture_default_str();
  move->add_option("--timeout", a->timeout, "seconds to wait for the controller's reply")
      ->capture_default_str()
      ->check(port::timeout_seconds());
  move->footer(
      "Exit codes: 0 done, 1 refused / no answer / motion ended in fault, 2 bad input "
      "(a pose out of range or refused as outside the workspace or near a singularity, "
      "a --time the velocity and acceleration limits do not allow).");
  move->callback([a] { run_move(a->bus, a->to, a->deg, a->time, a->timeout); });

  struct RunArgs {
    std::string bus = kDefaultBus;
    std::string what;
    double timeout = 0.5;
  };
  auto b = std::make_shared<RunArgs>();
  auto* run = app.add_subcommand(
      "run",
      "play a trajectory: `paper` (eq. 36) or FILE.csv (uploaded into the controller's table)");
  run->add_option("--bus", b->bus, kBusHelp)->capture_default_str();
  run->add_option("TRAJECTORY", b->what, "paper, or a CSV file t,alpha,beta,gamma")->required();
  run->add_option("--timeout", b->timeout, "seconds to wait for the controller's reply")
      ->capture_default_str()
      ->check(port::timeout_seconds());
  run->footer(
      "FILE.csv: rows t,alpha,beta,gamma (s, rad; commas or spaces; '#' comments; an optional "
      "header), "
      "at most 1024 rows, times increasing, every pose inside the workspace.\n"
      "Exit codes: 0 done, 1 refused / no answer / motion ended in fault, 2 bad input (a malformed "
      "or "
      "unplayable trajectory file: line and column named).");
  run->callback([b] { run_run(b->bus, b->what, b->timeout); });
}

void upload_table(HostClient& c, const std::string& path, const QTrajectoryFile& file) {
  check_for_upload(path, file);
  upload(c, path, file);
}

void follow_motion(HostClient& c, std::string_view what, double limit_s) {
  follow(c, what, limit_s, nullptr);
}

}  // namespace hip::tools
