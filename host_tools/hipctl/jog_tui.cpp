// host_tools/hipctl/jog_tui.cpp: the interactive jog UI. Keys:
//   q/a  w/s  e/d    motor 1/2/3 (or axis alpha/beta/gamma) + / -
//   m                toggle per motor <-> per platform axis
//   + / -            speed step up / down (0.01 ... 1 rad/s, the controller's default jog limit)
//   space            stop (rates to zero, then hold: the jog ends)
//   E / D / R        enable / disable / fault reset
//   x, Ctrl-C        quit (stops first)
// A terminal reports key presses, not releases: a key counts as held for first_hold after it is
// pressed (longer than the usual auto-repeat delay) and for repeat_hold after each repeated
// byte, so releasing it stops the jog within repeat_hold plus the controller's ramp. While a jog
// runs the UI streams HostJog every 20 ms (the controller's keepalive: the core ramps to rest
// 0.2 s after the last frame and latches host_keepalive_lost, so a killed or disconnected hipctl
// stops the joint too); after 1 s with no key held it sends hold, ending the jog. The readout
// (pose q, motor angles, torques, mode, faults, limits) comes from the status frames.
#include "host_tools/hipctl/jog_tui.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <csignal>
#include <string>

#include "firmware/app/host_command_map.hpp"
#include "firmware/app/host_protocol.hpp"
#include "firmware/control/mode_machine.hpp"
#include "firmware/control/trajectory_jog.hpp"
#include "firmware/model/workspace.hpp"
#include "host_tools/hipctl/bus_arg.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/host_client.hpp"
#include "host_tools/hipctl/raw_terminal.hpp"

namespace hip::tools {
namespace {

namespace host = app::host;
using Clock = std::chrono::steady_clock;
constexpr double kDeg = 180.0 / M_PI;
constexpr std::array kSpeeds = {0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0};  // rad/s
constexpr auto kStream = std::chrono::milliseconds(20);
constexpr auto kRedraw = std::chrono::milliseconds(100);
constexpr auto kIdleHold = std::chrono::seconds(1);

double secs(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

class JogUi {
 public:
  JogUi(const JogTuiOptions& o, HostClient& c) : o_(o), c_(c) {
    std::size_t best = 0;
    for (std::size_t k = 0; k < kSpeeds.size(); ++k)
      if (std::abs(kSpeeds[k] - o.speed) < std::abs(kSpeeds[best] - o.speed)) best = k;
    speed_ = best;
  }

  // Returns the signal that ended it (0: the quit key).
  int run(RawTerminal& term) {
    auto next = Clock::now();
    auto last_draw = Clock::now() - kRedraw;
    last_status_ = Clock::now();
    while (!RawTerminal::interrupted() && !quit_) {
      for (auto k = term.read_key(std::chrono::microseconds(0)); k;
           k = term.read_key(std::chrono::microseconds(0)))
        on_key(*k);
      if (quit_ || RawTerminal::interrupted()) break;
      tick();
      const auto now = Clock::now();
      if (now - last_draw >= kRedraw) {
        term.draw(screen());
        last_draw = now;
      }
      next += kStream;
      if (next < Clock::now()) next = Clock::now();
      const double left = secs(next - Clock::now());
      if (left > 0)
        c_.watch(left, [this](unsigned bit) {
          if (bit) last_status_ = Clock::now();
          return true;
        });
    }
    stop_jog();
    return RawTerminal::signal_number();
  }

 private:
  void on_key(char k) {
    static constexpr const char* kPlus = "qwe";
    static constexpr const char* kMinus = "asd";
    for (int i = 0; i < 3; ++i) {
      if (k == kPlus[i]) return press(i, +1);
      if (k == kMinus[i]) return press(i, -1);
    }
    switch (k) {
      case '+':
      case '=':
        speed_ = std::min(speed_ + 1, kSpeeds.size() - 1);
        break;
      case '-':
      case '_':
        speed_ = speed_ > 0 ? speed_ - 1 : 0;
        break;
      case ' ':
        release_all();
        stop_jog();
        note("stopped");
        break;
      case 'm':
        release_all();
        stop_jog();
        axis_frame_ = !axis_frame_;
        note(axis_frame_ ? "jogging per platform axis (alpha, beta, gamma)"
                         : "jogging per motor (1, 2, 3)");
        break;
      case 'E':
        command(host::Command::kEnable);
        break;
      case 'D':
        release_all();
        stop_jog();
        command(host::Command::kDisable);
        break;
      case 'R':
        command(host::Command::kFaultReset);
        break;
      case 'x':
      case 4:
        quit_ = true;
        break;  // 4 = Ctrl-D
      default:
        break;
    }
  }

  void press(int i, int sign) {
    const auto now = Clock::now();
    const bool repeat = dir_[i] == sign && now < held_until_[i];
    dir_[i] = sign;
    held_until_[i] =
        now + std::chrono::duration_cast<Clock::duration>(
                  std::chrono::duration<double>(repeat ? o_.repeat_hold : o_.first_hold));
    if (repeat)
      held_until_[i] = std::max(held_until_[i], first_until_[i]);
    else
      first_until_[i] = held_until_[i];
  }
  void release_all() { dir_ = {0, 0, 0}; }

  std::array<double, 3> rates() const {
    std::array<double, 3> r{};
    const auto now = Clock::now();
    for (int i = 0; i < 3; ++i)
      r[i] = (dir_[i] != 0 && now < held_until_[i]) ? dir_[i] * kSpeeds[speed_] : 0.0;
    return r;
  }

  hal::CanFrame frame(const std::array<double, 3>& r) {
    hal::CanFrame f =
        host::make_frame(*host::find_message(axis_frame_ ? host::id::kJogAxis : host::id::kJog));
    for (int i = 0; i < 3; ++i) host::write_physical(f, *host::kJogRates[i], r[i]);
    return f;
  }

  void tick() {
    const auto r = rates();
    const bool any = r[0] != 0 || r[1] != 0 || r[2] != 0;
    const auto now = Clock::now();
    if (any) last_active_ = now;
    if (any && !jogging_) {
      try {
        const HostReplyInfo rep = c_.request(frame(r), "jog");
        if (rep.accepted()) {
          jogging_ = true;
          jog_started_ = now;
          note("jog started");
        } else {
          release_all();
          note(fmt::format("jog {}", rep.text()));
        }
      } catch (const Failure& e) {
        release_all();
        note(e.what());
      }
      return;
    }
    if (!jogging_) return;
    // The controller ended the jog itself (a fault, a disable): stop streaming, say why.
    if (now - jog_started_ > std::chrono::milliseconds(300) &&
        c_.status().mode != static_cast<unsigned>(control::Mode::kMoving)) {
      jogging_ = false;
      sent_ = {0, 0, 0};
      release_all();
      note(fmt::format("jog ended by the controller: mode {}", c_.status().mode_name()));
      return;
    }
    if (!any && now - last_active_ > kIdleHold) {
      stop_jog();
      return;
    }
    hal::CanFrame f = frame(r);
    host::write_raw(f, host::signal(host::id::kJog, "seq"), c_.next_seq());
    c_.send(f);
    sent_ = r;
  }

  // Zero rates, then hold: the controller ends the jog (mode back to enabled).
  void stop_jog() {
    sent_ = {0, 0, 0};
    if (!jogging_) return;
    jogging_ = false;
    hal::CanFrame f = frame({0, 0, 0});
    for (int k = 0; k < 3; ++k) {
      host::write_raw(f, host::signal(host::id::kJog, "seq"), c_.next_seq());
      c_.send(f);
      c_.watch(0.02, nullptr);
    }
    try {
      const HostReplyInfo h = c_.command(host::Command::kHold);
      if (!h.accepted()) note(fmt::format("hold {}", h.text()));
      // The jog ramps to rest; a key pressed meanwhile would be a setpoint, not a new start.
      const auto until = Clock::now() + std::chrono::milliseconds(500);
      while (Clock::now() < until &&
             c_.status().mode == static_cast<unsigned>(control::Mode::kMoving))
        c_.watch(0.01, nullptr);
    } catch (const Failure& e) {
      note(e.what());
    }
  }

  void command(host::Command cmd) {
    try {
      note(fmt::format("{}: {}", command_name(cmd), c_.command(cmd).text()));
    } catch (const Failure& e) {
      note(e.what());
    }
  }

  void note(std::string s) { message_ = std::move(s); }

  std::string screen() const {
    const ControllerStatus& s = c_.status();
    const model::WorkspaceLimits<double> w{};
    const control::JogLimits<double> jl{};
    const double age = secs(Clock::now() - last_status_);
    std::string o;
    o += fmt::format("hipctl jog on {}    {}\n\n", c_.spec(),
                     age > 1.0 ? fmt::format("NO STATUS from the controller for {:.1f} s", age)
                               : std::string("live"));
    o += fmt::format("mode    {:<10} faults {} ({})   drives", s.mode_name(), s.fault_count,
                     s.fault_name());
    for (int i = 0; i < 3; ++i)
      o += fmt::format(" {}:{}", i + 1,
                       s.drive_faulted(i)   ? "FAULT"
                       : s.drive_enabled(i) ? "on"
                                            : "off");
    o += "\n";
    o += fmt::format(
        "pose q  alpha {:+8.3f}  beta {:+8.3f}  gamma {:+8.3f} deg   tracking error {:.3f} deg\n",
        s.q[0] * kDeg, s.q[1] * kDeg, s.q[2] * kDeg, s.tracking_error * kDeg);
    o += fmt::format("motors  theta1 {:+8.3f}  theta2 {:+8.3f}  theta3 {:+8.3f} deg\n",
                     s.theta[0] * kDeg, s.theta[1] * kDeg, s.theta[2] * kDeg);
    o +=
        fmt::format("torque  tau1 {:+7.4f}  tau2 {:+7.4f}  tau3 {:+7.4f} N.m   bus load {:.1f} %\n",
                    s.torque[0], s.torque[1], s.torque[2], s.bus_load);
    o += fmt::format(
        "limits  alpha {:.0f}..{:.0f}  beta {:.0f}..{:.0f}  gamma {:.0f}..{:.0f} deg   jog <= {:g} "
        "rad/s, "
        "keepalive {:g} s\n\n",
        w.alpha_min * kDeg, w.alpha_max * kDeg, w.beta_min * kDeg, w.beta_max * kDeg,
        w.gamma_min * kDeg, w.gamma_max * kDeg, jl.max_rate, jl.keepalive_timeout);
    o += fmt::format(
        "jog     frame {:<5}  speed {:.2f} rad/s  {}  sent {:+.3f} {:+.3f} {:+.3f} rad/s\n",
        axis_frame_ ? "axis" : "motor", kSpeeds[speed_], jogging_ ? "streaming" : "idle     ",
        sent_[0], sent_[1], sent_[2]);
    o += fmt::format("        {}\n\n", message_);
    if (axis_frame_)
      o += "keys    q/a alpha +/-   w/s beta +/-   e/d gamma +/-   m per motor\n";
    else
      o += "keys    q/a motor 1 +/-   w/s motor 2 +/-   e/d motor 3 +/-   m per axis\n";
    o += "        +/- speed   space stop   E enable   D disable   R reset   x quit";
    return o;
  }

  const JogTuiOptions& o_;
  HostClient& c_;
  std::size_t speed_ = 3;
  bool axis_frame_ = false;
  bool jogging_ = false;
  bool quit_ = false;
  std::array<int, 3> dir_{};
  std::array<Clock::time_point, 3> held_until_{}, first_until_{};
  std::array<double, 3> sent_{};
  Clock::time_point last_active_{}, last_status_{}, jog_started_{};
  std::string message_ = "ready: press E to enable, then hold a motion key";
};

}  // namespace

void run_jog_tui(const JogTuiOptions& o) {
  HostClient c(open_bus_or_throw(o.bus), o.bus, o.timeout);
  c.fresh_status();  // an unreachable controller: one clear line before the screen changes
  int sig = 0;
  {
    RawTerminal term;
    JogUi ui(o, c);
    sig = ui.run(term);
  }  // terminal restored here, also when run() throws
  if (sig != 0 && sig != SIGINT)
    throw Failure(fmt::format("jog: stopped by signal {}", sig));  // Ctrl-C = quit
}

}  // namespace hip::tools
