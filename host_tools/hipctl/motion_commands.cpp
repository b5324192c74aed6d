// host_tools/hipctl/motion_commands.cpp: `hipctl move --to ALPHA,BETA,GAMMA [--deg]` and
// `hipctl run paper|FILE.csv`: start a motion with HostMove / HostCommand(run trajectory), follow
// it on the status frames (progress every 0.5 s) until the controller leaves `moving`, then print
// a tracking summary (largest tracking error, final pose). A target outside the protocol's range
// or refused as outside the workspace / inside the singularity margin is bad input (exit 2).
//
// Not offered, because the controller cannot honour them: `move --time` (the controller plans the
// shortest minimum-jerk move within its limits and refuses a duration, host_server.hpp), and
// streaming a FILE.csv (the host protocol has no upload message): a file is checked (line and
// column named) and then refused with that reason; `run paper` plays the paper's eq. 36.
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "firmware/app/host_protocol.hpp"
#include "firmware/control/mode_machine.hpp"
#include "host_tools/hipctl/bus_arg.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/commands.hpp"
#include "host_tools/hipctl/host_client.hpp"
#include "host_tools/hipctl/parse.hpp"
#include "host_tools/hipctl/trajectory_file.hpp"

namespace hip::tools {

namespace {

namespace host = app::host;
constexpr double kDeg = 180.0 / M_PI;

void throw_refusal(std::string_view what, const HostReplyInfo& r) {
  using R = host::RefusalReason;
  const std::string msg = fmt::format("{}: {}", what, r.text());
  if (r.result == R::kOutOfWorkspace || r.result == R::kNearSingularity || r.result == R::kOutOfRange) throw BadInput(msg);
  throw Failure(msg);
}

// Follows a motion until the controller is no longer moving; prints progress and the summary.
void follow(HostClient& c, double limit_s, const std::vector<double>* target) {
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
        if (s.mode == static_cast<unsigned>(control::Mode::kMoving)) moving_seen = true;
        else if (moving_seen || elapsed > 0.3) done = true;
      }
      return !done;
    });
    elapsed += step;
    if (elapsed - last_print >= 0.5) {
      const ControllerStatus& s = c.status();
      fmt::print("  t {:5.2f} s  q {:7.2f} {:7.2f} {:7.2f} deg  tracking error {:.3f} deg\n", s.progress,
                 s.q[0] * kDeg, s.q[1] * kDeg, s.q[2] * kDeg, s.tracking_error * kDeg);
      std::fflush(stdout);
      last_print = elapsed;
    }
  }
  const ControllerStatus& s = c.status();
  if (!done) throw Failure(fmt::format("motion still running after {:.0f} s (mode {})", limit_s, s.mode_name()));
  std::string summary = fmt::format("done: mode {}, max tracking error {:.3f} deg, final q {:.2f} {:.2f} {:.2f} deg",
                                    s.mode_name(), max_err * kDeg, s.q[0] * kDeg, s.q[1] * kDeg, s.q[2] * kDeg);
  if (target) {
    double e = 0;
    for (int i = 0; i < 3; ++i) e = std::max(e, std::abs((*target)[i] - s.q[i]));
    summary += fmt::format(", final error {:.3f} deg", e * kDeg);
  }
  fmt::print("{}\n", summary);
  if (s.mode == static_cast<unsigned>(control::Mode::kFault)) throw Failure(fmt::format("motion ended in fault: {}", s.fault_name()));
}

void run_move(const std::string& spec, const std::vector<std::string>& to, bool deg, double time, double timeout) {
  auto q = parse_triple("--to", to);
  if (time != 0) throw BadInput("--time: the controller plans the shortest move within its limits and takes no duration");
  const host::Message& m = *host::find_message(host::id::kMove);
  std::vector<double> target(3);
  const char* names[3] = {"alpha", "beta", "gamma"};
  for (int i = 0; i < 3; ++i) {
    target[i] = deg ? q[i] / kDeg : q[i];
    const host::Signal& s = *host::find_signal(m, names[i]);
    if (target[i] < s.min || target[i] > s.max) {
      throw BadInput(fmt::format("--to: {} = {} rad is outside the protocol's range {}..{} rad", names[i], target[i], s.min, s.max));
    }
  }
  HostClient c(open_bus_or_throw(spec), spec, timeout);
  hal::CanFrame f = host::make_frame(m);
  for (int i = 0; i < 3; ++i) host::write_physical(f, *host::find_signal(m, names[i]), target[i]);
  const HostReplyInfo r = c.request(f, "move");
  if (!r.accepted()) throw_refusal("move", r);
  fmt::print("move to {:.2f} {:.2f} {:.2f} deg: accepted\n", target[0] * kDeg, target[1] * kDeg, target[2] * kDeg);
  follow(c, 30.0, &target);
}

void run_run(const std::string& spec, const std::string& what, double timeout) {
  if (what != "paper") {
    const QTrajectoryFile file = read_trajectory_file(what);  // BadInput: FILE:LINE:COL
    throw BadInput(fmt::format("{}: valid ({} rows, {:.2f} s), but the host protocol has no upload message: "
                               "only `run paper` can be played", what, file.rows(), file.t_end()));
  }
  HostClient c(open_bus_or_throw(spec), spec, timeout);
  const HostReplyInfo r = c.command(host::Command::kRunTrajectory, 0);
  if (!r.accepted()) throw_refusal("run paper", r);
  fmt::print("run paper (eq. 36): accepted\n");
  follow(c, 60.0, nullptr);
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
  auto* move = app.add_subcommand("move", "minimum-jerk move of the platform to q = (alpha, beta, gamma)");
  move->add_option("--bus", a->bus, kBusHelp)->capture_default_str();
  move->add_option("--to", a->to, "ALPHA,BETA,GAMMA (rad, or deg with --deg)")->required()->expected(1, 3);
  move->add_flag("--deg", a->deg, "--to is in degrees");
  move->add_option("--time", a->time, "not supported: the controller plans the shortest move (must be 0)");
  move->add_option("--timeout", a->timeout, "seconds to wait for the controller's reply")->capture_default_str();
  move->footer("Exit codes: 0 done, 1 refused / no answer / motion ended in fault, 2 bad input "
               "(a pose out of range or refused as outside the workspace or near a singularity).");
  move->callback([a] { run_move(a->bus, a->to, a->deg, a->time, a->timeout); });

  struct RunArgs {
    std::string bus = kDefaultBus;
    std::string what;
    double timeout = 0.5;
  };
  auto b = std::make_shared<RunArgs>();
  auto* run = app.add_subcommand("run", "play a trajectory: `paper` (eq. 36); FILE.csv is checked only (no upload message)");
  run->add_option("--bus", b->bus, kBusHelp)->capture_default_str();
  run->add_option("TRAJECTORY", b->what, "paper, or a CSV file t,alpha,beta,gamma")->required();
  run->add_option("--timeout", b->timeout, "seconds to wait for the controller's reply")->capture_default_str();
  run->footer("Exit codes: 0 done, 1 refused / no answer / motion ended in fault, 2 bad input (a malformed or "
              "unplayable trajectory file: line and column named).");
  run->callback([b] { run_run(b->bus, b->what, b->timeout); });
}

}  // namespace hip::tools
