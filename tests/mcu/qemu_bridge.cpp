// tests/mcu/qemu_bridge.cpp: the world of the closed-loop emulation image
// (hip_stm32f405_firmware_qemu, firmware/port/stm32f405/semihosting_can.hpp): the three emulated
// EPOS4 drives (sim/epos) and the Simbody plant (sim/plant) on the other side of the image's two
// semihosting pipes, advanced in the image's own time, plus the scripted host of a whole session
// (World::host_script: enable, the paper trajectory, a move, a move stopped midway, a jog,
// disable). It follows
// lockstep_runner.hpp's order of events: drives and plant exchange current and angle every 0.1 ms
// sub-step; a frame the image sent is delivered at the first sub-step at or after its stamp; at a
// SYNC's delivery the plant ends its mechanics interval and the drives sense their motors; the
// mechanism rests on its home lock until all three drives are in operation enabled. No bus timing
// model: a frame takes no time on the wire. Usage: qemu_bridge DIR      (makes DIR/can_to_sim and
// DIR/can_from_sim, prints "bridge: ready", serves until the image stops; then prints "bridge: done
// ..." with what it saw; cut_exchange=1 there: the image stopped part-way through an exchange,
// as when the test kills QEMU after the session's last line)
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "firmware/app/host_frame_check.hpp"
#include "firmware/app/host_protocol.hpp"
#include "firmware/canopen/cia301.hpp"
#include "firmware/control/mode_machine.hpp"
#include "firmware/model/default_parameters.hpp"
#include "firmware/port/stm32f405/semihosting_can_wire.hpp"
#include "sim/epos/epos4_drive.hpp"
#include "sim/epos/frame_sink.hpp"
#include "sim/plant/plant.hpp"

namespace {

using namespace hip;
namespace wire = hip::port::wire;

// kEnd: the image's end of the pipe closed (QEMU stopped or was killed), possibly part-way
// through an exchange: the test kills QEMU once the session's last line is out, while the image
// still exchanges, and the image writes an exchange's header and its frames in two calls.
enum class Read { kComplete, kEnd, kError };

Read read_all(int fd, void* p, std::size_t n, bool& partial) {
  auto* b = static_cast<char*>(p);
  partial = false;
  while (n > 0) {
    const ssize_t r = ::read(fd, b, n);
    if (r == 0) return Read::kEnd;
    if (r < 0) {
      if (errno == EINTR) continue;
      return Read::kError;
    }
    b += r;
    n -= static_cast<std::size_t>(r);
    partial = n > 0;
  }
  return Read::kComplete;
}

bool write_all(int fd, const void* p, std::size_t n) {
  auto* b = static_cast<const char*>(p);
  while (n > 0) {
    const ssize_t r = ::write(fd, b, n);
    if (r <= 0) return false;
    b += r;
    n -= static_cast<std::size_t>(r);
  }
  return true;
}

hal::CanFrame command(app::host::Command c, std::uint8_t seq) {
  return app::host::command_frame(c, seq);
}

class World {
 public:
  static constexpr hal::Nanos kStep = 100'000;

  World() : plant_(model::default_parameters<double>()) {
    plant_.reset(Eigen::Vector3d::Zero());
    for (int i = 0; i < 3; ++i)
      drives_[static_cast<std::size_t>(i)] = std::make_unique<sim::epos::Epos4Drive>(
          static_cast<canopen::NodeId>(i + 1), sinks_[static_cast<std::size_t>(i)]);
  }

  // The image's frames, then the world up to `to`; the frames sent meanwhile go to `out`.
  void exchange(const std::vector<hal::CanFrame>& in, hal::Nanos to,
                std::deque<hal::CanFrame>& out) {
    for (const hal::CanFrame& f : in) pending_.push_back(f);
    while (t_ < to) substep(out);
  }

  hal::Nanos now() const { return t_; }
  control::Mode mode() const { return mode_; }
  bool moved() const { return moved_; }
  int step() const { return static_cast<int>(step_); }
  bool stopped_midway() const { return stopped_midway_; }
  std::uint64_t syncs() const { return syncs_; }

 private:
  void substep(std::deque<hal::CanFrame>& out) {
    if (!powered_) {
      for (auto& d : drives_) d->power_on(t_);
      powered_ = true;
    }
    bool sync = false;
    while (!pending_.empty() && pending_.front().timestamp <= t_) {
      const hal::CanFrame f = pending_.front();
      pending_.pop_front();
      if (f.id == canopen::cob::kSync && !f.rtr && !sync) {
        sync = true;
        ++syncs_;
        if (released_) plant_.close_interval();
        for (int i = 0; i < 3; ++i) drives_[static_cast<std::size_t>(i)]->sense(plant_.feedback(i));
      }
      host_script(f, out);
      for (auto& d : drives_) d->on_frame(f, t_);
    }
    std::array<sim::MotorCommand, 3> cmd{};
    for (int i = 0; i < 3; ++i)
      cmd[static_cast<std::size_t>(i)] =
          drives_[static_cast<std::size_t>(i)]->step(t_, kStep, plant_.feedback(i));
    for (std::size_t i = 0; i < 3; ++i) {
      for (hal::CanFrame f : sinks_[i].frames) {
        f.timestamp = t_;
        out.push_back(f);
        // Every drive hears the others (heartbeats, EMCY), as on the bus.
        for (std::size_t j = 0; j < 3; ++j)
          if (j != i) drives_[j]->on_frame(f, t_);
      }
      sinks_[i].frames.clear();
    }
    if (!released_) {
      bool all = true;
      for (const auto& d : drives_)
        all = all && d->state() == canopen::cia402::State::kOperationEnabled;
      released_ = all;
    }
    if (released_) plant_.step(static_cast<double>(kStep) * 1e-9, cmd);
    t_ += kStep;
  }

  // The scripted host, a whole session, one step after another as the node's StatusMode frames
  // show it ready for the next: enable; the paper trajectory; a move; a second move stopped by a
  // hold 0.15 s after it starts moving (TrajectoryPlayer::stop_at in that cycle); a jog (the jog
  // frame streamed every 20 ms as its keepalive, 0.5 s at -0.2 rad/s in alpha, then a hold, which
  // ramps it to rest, with the keepalive going on at zero); disable. The node logs its cycle budget
  // when it is back in ready.
  void host_script(const hal::CanFrame& f, std::deque<hal::CanFrame>& out) {
    using app::host::id::kJogAxis;
    using app::host::id::kMove;
    auto put = [&](hal::CanFrame& cf, const app::host::Signal& s, double v) {
      app::host::write_physical(cf, s, v);
    };
    auto emit = [&](hal::CanFrame cf) {
      app::host::seal(cf);
      cf.timestamp = t_;
      out.push_back(cf);
    };
    // Every jog frame with a seq of its own (the controller refuses a repeated one).
    auto jog_frame = [&](std::uint8_t, double alpha_rate) {
      hal::CanFrame cf = app::host::make_frame(*app::host::find_message(kJogAxis));
      put(cf, app::host::signal(kJogAxis, "seq"), jog_seq_++);
      put(cf, app::host::signal(kJogAxis, "rate1"), alpha_rate);  // rad/s
      last_jog_ = t_;
      return cf;
    };
    // The keepalive goes on with a zero setpoint after the jog's 0.5 s until the hold has brought
    // the joint to rest (a lost keepalive while jogging is a fault, supervisor.hpp).
    if (f.id == canopen::cob::kSync && step_ == Step::kJogging && t_ - last_jog_ >= 20'000'000)
      emit(jog_frame(5, t_ < jog_until_ ? -0.2 : 0.0));
    if (f.id != app::host::id::kStatusMode || f.extended) return;
    mode_ = static_cast<control::Mode>(
        app::host::read_physical(f, app::host::signal(app::host::id::kStatusMode, "mode")));
    const bool enabled = mode_ == control::Mode::kEnabled, moving = mode_ == control::Mode::kMoving;
    switch (step_) {
      case Step::kEnable:
        if (mode_ != control::Mode::kReady) break;
        emit(command(app::host::Command::kEnable, 1));
        step_ = Step::kPaper;
        break;
      case Step::kPaper:
        if (!enabled) break;
        emit(command(app::host::Command::kRunTrajectory, 2));
        step_ = Step::kPaperRunning;
        break;
      case Step::kPaperRunning:
        if (moving) moved_ = true;
        if (moved_ && enabled) {
          hal::CanFrame cf = app::host::make_frame(*app::host::find_message(kMove));
          put(cf, app::host::signal(kMove, "alpha"), 0.1);
          put(cf, app::host::signal(kMove, "beta"), -0.1);
          put(cf, app::host::signal(kMove, "gamma"), 0.05);
          put(cf, app::host::signal(kMove, "seq"), 3);
          emit(cf);
          step_ = Step::kMoveRunning;
        }
        break;
      case Step::kMoveRunning:
        if (moving) move_seen_ = true;
        if (move_seen_ && enabled) {
          hal::CanFrame cf = app::host::make_frame(*app::host::find_message(kMove));
          put(cf, app::host::signal(kMove, "alpha"), -0.15);
          put(cf, app::host::signal(kMove, "beta"), 0.1);
          put(cf, app::host::signal(kMove, "gamma"), -0.05);
          put(cf, app::host::signal(kMove, "seq"), 8);
          emit(cf);
          step_ = Step::kMoveToStop;
        }
        break;
      case Step::kMoveToStop:
        // The stop request arrives mid-move, at speed: the controller plans the stop (to rest
        // from the present state) within that cycle. A move that ends first leaves
        // stopped_midway at 0 (check_cycle_budget.py fails on it).
        if (moving && stop_move_since_ == 0) stop_move_since_ = t_;
        if (moving && stop_move_since_ != 0 && !stopped_midway_ &&
            t_ - stop_move_since_ >= 150'000'000) {
          emit(command(app::host::Command::kHold, 9));
          stopped_midway_ = true;
        }
        if (stop_move_since_ != 0 && enabled) {
          emit(jog_frame(4, -0.2));
          jog_until_ = t_ + 500'000'000;
          step_ = Step::kJogging;
        }
        break;
      case Step::kJogging:
        if (moving) jog_seen_ = true;
        if (jog_seen_ && moving && t_ >= jog_until_ && !hold_sent_) {
          emit(command(app::host::Command::kHold, 6));  // ends the jog: it ramps to rest
          hold_sent_ = true;
        }
        if (hold_sent_ && enabled) {
          emit(command(app::host::Command::kDisable, 7));
          step_ = Step::kDisabled;
        }
        break;
      case Step::kDisabled:
        break;
    }
  }

  enum class Step : std::uint8_t {
    kEnable,
    kPaper,
    kPaperRunning,
    kMoveRunning,
    kMoveToStop,
    kJogging,
    kDisabled
  };
  sim::Plant plant_;
  std::array<sim::epos::FrameQueue, 3> sinks_{};
  std::array<std::unique_ptr<sim::epos::Epos4Drive>, 3> drives_{};
  std::deque<hal::CanFrame> pending_;
  hal::Nanos t_ = 0;
  bool powered_ = false, released_ = false;
  Step step_ = Step::kEnable;
  bool moved_ = false, move_seen_ = false, jog_seen_ = false, hold_sent_ = false;
  bool stopped_midway_ = false;  // the hold went out while the second move was moving
  hal::Nanos jog_until_ = 0, last_jog_ = 0, stop_move_since_ = 0;
  std::uint8_t jog_seq_ = 100;  // the jog frames' seq (the commands use 1-3)
  control::Mode mode_ = control::Mode::kBoot;
  std::uint64_t syncs_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  // run_qemu_closed_loop.py kills QEMU once the session's budget line is out. A write to its pipe
  // then fails with EPIPE and ends the loop, so the bridge still prints its last line; without
  // this SIGPIPE killed it whenever QEMU died while the bridge was writing (a race that a loaded
  // machine loses), and the session's summary was missing from the log.
  std::signal(SIGPIPE, SIG_IGN);
  if (argc != 2) {
    std::fprintf(stderr, "usage: qemu_bridge DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  const std::string to_sim = dir + "/can_to_sim", from_sim = dir + "/can_from_sim";
  for (const std::string& p : {to_sim, from_sim}) {
    if (::mkfifo(p.c_str(), 0600) != 0 && errno != EEXIST) {
      std::fprintf(stderr, "qemu_bridge: cannot make the pipe %s: %s\n", p.c_str(),
                   std::strerror(errno));
      return 2;
    }
  }
  std::printf("bridge: ready\n");
  std::fflush(stdout);
  // The image opens can_to_sim, then can_from_sim: the same order here, or both would wait.
  const int in = ::open(to_sim.c_str(), O_RDONLY);
  const int out = ::open(from_sim.c_str(), O_WRONLY);
  if (in < 0 || out < 0) {
    std::fprintf(stderr, "qemu_bridge: cannot open the pipes: %s\n", std::strerror(errno));
    return 1;
  }
  World world;
  std::deque<hal::CanFrame> outbox;
  std::vector<hal::CanFrame> frames;
  std::array<wire::Frame, wire::kMaxFrames> buf{};
  std::uint64_t exchanges = 0;
  bool cut = false;  // the image stopped part-way through an exchange
  for (;;) {
    wire::Header h;
    bool partial = false;
    Read got = read_all(in, &h, sizeof h, partial);
    if (got == Read::kComplete && (h.magic != wire::kMagic || h.count > wire::kMaxFrames)) {
      std::fprintf(stderr,
                   "qemu_bridge: malformed exchange from the image (magic %#x, %u frames)\n",
                   static_cast<unsigned>(h.magic), static_cast<unsigned>(h.count));
      return 1;
    }
    if (got == Read::kComplete) {
      got = read_all(in, buf.data(), h.count * sizeof(wire::Frame), partial);
      partial = partial || got == Read::kEnd;  // the header without its frames
    }
    if (got == Read::kError) {
      std::fprintf(stderr, "qemu_bridge: reading the image's pipe: %s\n", std::strerror(errno));
      return 1;
    }
    if (got == Read::kEnd) {
      cut = partial;
      break;
    }
    frames.clear();
    for (std::uint32_t i = 0; i < h.count; ++i) frames.push_back(wire::from_wire(buf[i]));
    world.exchange(frames, h.advance_to_ns, outbox);
    wire::Header r;
    r.now_ns = world.now();
    r.count = static_cast<std::uint32_t>(std::min<std::size_t>(outbox.size(), wire::kMaxFrames));
    for (std::uint32_t i = 0; i < r.count; ++i) {
      buf[i] = wire::to_wire(outbox.front());
      outbox.pop_front();
    }
    if (!write_all(out, &r, sizeof r) || !write_all(out, buf.data(), r.count * sizeof(wire::Frame)))
      break;
    ++exchanges;
  }
  std::printf(
      "bridge: done exchanges=%llu syncs=%llu t=%.3f s mode=%d moved=%d session_step=%d "
      "stopped_midway=%d cut_exchange=%d\n",
      static_cast<unsigned long long>(exchanges), static_cast<unsigned long long>(world.syncs()),
      static_cast<double>(world.now()) * 1e-9, static_cast<int>(world.mode()),
      world.moved() ? 1 : 0, world.step(), world.stopped_midway() ? 1 : 0, cut ? 1 : 0);
  return 0;
}
