// sim/runner/realtime_sim.cpp: see realtime_sim.hpp.
#include "sim/runner/realtime_sim.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "firmware/canopen/cia301.hpp"
#include "hal/can_text.hpp"
#include "hal/linux/line_log.hpp"
#include "hal/linux/monotonic_clock.hpp"
#include "hal/open_bus.hpp"
#include "sim/epos/epos4_drive.hpp"
#include "sim/runner/plot.hpp"
#include "sim/runner/sync_exchange.hpp"
#include "sim/runner/telemetry_log.hpp"

namespace hip::sim::runner {

namespace {

// The SYNC answer times kept for the statistics (the first this many; the summary says how many).
constexpr std::size_t kSyncAnswersKept = 1'000'000;
// How long without a SYNC before the pose log goes on at the plant's clock, one row per interval:
// longer than a SYNC period with its jitter, so a running master's rows stay at its SYNCs.
constexpr hal::Nanos kPoseWithoutSync = 1'500'000;

// Sends on the shared bus and logs the candump line of every frame it sent.
class LoggingSink final : public epos::FrameSink {
 public:
  LoggingSink(hal::CanBus& bus, hal::LineLog* log, std::string_view channel, std::uint64_t& sent)
      : bus_(bus), log_(log), channel_(channel), sent_(sent) {}
  void emit(const hal::CanFrame& frame) override {
    if (bus_.send(frame) == hal::SendStatus::kOk) ++sent_;
    if (log_) {
      const hal::Nanos now = hal::monotonic_clock().now();
      log_->line(hal::format_candump_log(frame, now + hal::realtime_offset(), channel_), now);
    }
  }

 private:
  hal::CanBus& bus_;
  hal::LineLog* log_;
  std::string channel_;
  std::uint64_t& sent_;
};

}  // namespace

RealtimeReport run_realtime(const RealtimeOptions& o, const std::atomic<bool>& stop) {
  // The logs stream to disk as they are made (hal/linux/line_log.hpp) and are opened before the
  // run: a bad path is refused at once, and a killed run leaves them complete up to its last
  // 100 ms.
  const bool logging = !o.out_dir.empty();
  hal::LineLog bus_log, telemetry, poses;
  auto open_log = [](hal::LineLog& log, const std::string& path, const std::string& what) {
    if (const std::string e = log.open(path, what); !e.empty()) throw std::invalid_argument(e);
  };
  if (logging) {
    open_log(bus_log, o.out_dir + "/bus.log", "bus log");
    open_log(telemetry, o.out_dir + "/telemetry.csv", "telemetry CSV");
  }
  if (!o.pose_log.empty()) open_log(poses, o.pose_log, "pose log");
  hal::OpenBusResult opened = hal::open_bus(o.bus);
  if (!opened) throw std::invalid_argument(opened.error);
  hal::CanBus& bus = *opened.bus;
  const std::string channel(hal::log_channel_name(o.bus));
  RealtimeReport rep;

  std::array<std::unique_ptr<LoggingSink>, 3> sinks;
  std::array<std::unique_ptr<epos::Epos4Drive>, 3> drives;
  for (int n : o.nodes) {
    if (n < 1 || n > 3)
      throw std::runtime_error(fmt::format("--nodes: node {} is not 1, 2 or 3", n));
    const auto i = static_cast<std::size_t>(n - 1);
    if (drives[i]) throw std::runtime_error(fmt::format("--nodes: node {} given twice", n));
    sinks[i] =
        std::make_unique<LoggingSink>(bus, logging ? &bus_log : nullptr, channel, rep.frames_sent);
    drives[i] = std::make_unique<epos::Epos4Drive>(static_cast<canopen::NodeId>(n), *sinks[i],
                                                   o.drive_config[i]);
  }

  DriveSet present{};  // the emulated drives, by axis
  for (std::size_t i = 0; i < 3; ++i) present[i] = drives[i].get();

  // The plant's intervals end at the SYNCs (Plant::close_interval, as in lockstep); the longer
  // interval is only the fallback while SYNCs are late or absent (and one RK4 step covers it).
  PlantOptions plant_options = o.plant;
  plant_options.mechanics_interval = 1.5 * o.plant.mechanics_interval;
  plant_options.max_step = std::max(o.plant.max_step, plant_options.mechanics_interval);
  Plant plant(o.parameters, plant_options);
  plant.reset(o.q0);

  const hal::Nanos start = hal::monotonic_clock().now();
  for (auto& d : drives)
    if (d) d->power_on(start);
  if (logging) telemetry.line(telemetry_csv_header(), start);
  if (poses.is_open()) poses.line("t_mono_ns,q1,q2,q3,at_sync", start);
  hal::Nanos last_pose = start;
  auto log_pose = [&](hal::Nanos t, bool at_sync) {
    const Eigen::Vector3d q = plant.q();
    fmt::format_to(std::back_inserter(poses.begin_line()), "{},{:.9g},{:.9g},{:.9g},{}", t, q(0),
                   q(1), q(2), at_sync ? 1 : 0);
    poses.end_line(t);
    last_pose = t;
  };
  double lag_sum = 0;
  bool warned = false;
  bool released = false;
  const hal::Nanos end =
      o.duration_s > 0 ? start + static_cast<hal::Nanos>(o.duration_s * 1e9) : INT64_MAX;
  const std::uint64_t max_steps =
      o.duration_s > 0
          ? static_cast<std::uint64_t>(o.duration_s * 1e9 / static_cast<double>(o.step))
          : 0;
  hal::CanFrame f;
  std::vector<hal::Nanos> answers;  // SYNC answer times, reserved: no allocation per frame
  answers.reserve(std::min<std::uint64_t>(max_steps > 0 ? max_steps / 10 + 16 : kSyncAnswersKept,
                                          kSyncAnswersKept));

  // The plant's state is at wall time t_plant; cmd holds from there until the next event.
  hal::Nanos t_plant = start;
  std::array<MotorCommand, 3> cmd{};
  auto advance_plant = [&](hal::Nanos t) {
    if (released && t > t_plant) plant.step(static_cast<double>(t - t_plant) * 1e-9, cmd);
    t_plant = std::max(t_plant, t);
  };
  auto step_drives = [&](hal::Nanos t) {
    for (std::size_t i = 0; i < 3; ++i)
      if (drives[i]) cmd[i] = drives[i]->step(t, o.step, plant.feedback(static_cast<int>(i)));
    // The holding brake (if the plant has one) follows each drive's brake output.
    for (std::size_t i = 0; i < 3; ++i)
      plant.set_brake_output(static_cast<int>(i), !drives[i] || drives[i]->brake_engaged());
    if (!released) {  // on the home lock until every emulated drive is enabled
                      // (lockstep_runner.hpp)
      released = true;
      for (const auto& d : drives)
        released = released && (!d || d->state() == canopen::cia402::State::kOperationEnabled);
    }
  };
  step_drives(start);
  // Steps fall on start + k * step until the first SYNC, then on t_sync + k * step after each
  // SYNC: the SYNC's arrival is an exchange instant of its own (the plant is brought to it, the
  // drives sense there and latch, the interval ends), exactly as the SYNC's sub-step in lockstep.
  hal::Nanos next = start + o.step;
  while (!stop.load(std::memory_order_relaxed) && next <= end) {
    // Until the next step is due, answer what arrives the moment it arrives (a deadline in the
    // past polls: what is pending is still handled before the step).
    const hal::RecvResult r = bus.receive(f, next);
    if (r.status == hal::RecvStatus::kError) continue;
    if (r.status == hal::RecvStatus::kFrame) {
      const hal::Nanos t_rx = hal::monotonic_clock().now();
      ++rep.frames_received;
      if (logging)
        bus_log.line(hal::format_candump_log(f, t_rx + hal::realtime_offset(), channel), t_rx);
      const bool sync = f.id == canopen::cob::kSync && !f.rtr;
      // From the kernel's receive stamp where the backend gives one (UDP, SocketCAN): the
      // wake-up latency counts too.
      // Never before the plant's time (a stamp older than a step already taken) nor after now.
      const hal::Nanos t_sync =
          sync ? std::max(t_plant, std::min(f.timestamp != 0 ? f.timestamp : t_rx, t_rx)) : 0;
      if (sync) {
        while (t_sync - t_plant > o.step) {  // behind: the whole steps first
          advance_plant(t_plant + o.step);
          step_drives(t_plant);
          ++rep.steps;
        }
        advance_plant(t_sync);
        sync_arrived(plant, released, present, SyncLatch::kPrediction);
      }
      for (auto& d : drives)
        if (d) d->on_frame(f, t_rx);
      if (sync) {
        ++rep.syncs;
        if (answers.size() < answers.capacity())
          answers.push_back(hal::monotonic_clock().now() - t_sync);
        // After the TPDOs are out: the interval's integration does not delay them.
        sync_answered(plant, released, SyncLatch::kPrediction);
        if (poses.is_open()) log_pose(t_sync, true);
        step_drives(t_sync);  // the torque the SYNC applied, from now
        next = t_sync + o.step;
      }
      continue;
    }
    if (r.status != hal::RecvStatus::kTimeout)
      throw std::runtime_error(fmt::format("bus {} went down", o.bus));
    const hal::Nanos now = hal::monotonic_clock().now();
    const hal::Nanos lag = now - next;
    lag_sum += static_cast<double>(lag);
    rep.worst_lag = std::max(rep.worst_lag, lag);
    if (lag > o.lag_tolerance) {
      ++rep.late_steps;
      if (!warned) {
        std::fprintf(stderr, "hip-sim: behind real time: step %llu started %.3f ms late\n",
                     static_cast<unsigned long long>(rep.steps), static_cast<double>(lag) * 1e-6);
        warned = true;
      }
    }
    advance_plant(next);
    step_drives(next);
    ++rep.steps;
    next += o.step;
    // Without SYNCs (no master, or a silent one) the pose is logged on the plant's own clock.
    if (poses.is_open() && t_plant - last_pose >= kPoseWithoutSync) log_pose(t_plant, false);
    bus_log.flush_if_due(now);
    poses.flush_if_due(now);
    if (logging && rep.steps % 10 == 0) {
      TelemetryRow row;
      row.t = static_cast<double>(t_plant - start) * 1e-9;
      const Eigen::Vector3d q = plant.q(), th = plant.theta(), tm = plant.motor_torques(),
                            c = plant.motor_currents();
      for (std::size_t i = 0; i < 3; ++i) {
        const int a = static_cast<int>(i);
        row.q[i] = q(a);
        row.theta[i] = th(a);
        row.taum[i] = tm(a);
        row.current[i] = c(a);
        row.statusword[i] = drives[i] ? drives[i]->statusword() : 0;
      }
      // The desired pose lives in the firmware: qd, tau and err stay 0 here.
      append_csv_row(telemetry.begin_line(), row);
      telemetry.end_line(now);
    }
  }
  rep.simulated_s = static_cast<double>(t_plant - start) * 1e-9;
  rep.mean_lag_us = rep.steps ? lag_sum / static_cast<double>(rep.steps) * 1e-3 : 0;
  for (std::size_t i = 0; i < 3; ++i) rep.statusword[i] = drives[i] ? drives[i]->statusword() : 0;
  rep.q = plant.q();
  if (!answers.empty()) {
    auto pct = [&](double p) {
      const auto i = static_cast<std::ptrdiff_t>(p * static_cast<double>(answers.size() - 1));
      std::nth_element(answers.begin(), answers.begin() + i, answers.end());
      return answers[static_cast<std::size_t>(i)];
    };
    rep.sync_answer_median = pct(0.5);
    rep.sync_answer_p99 = pct(0.99);
    rep.sync_answer_max = *std::max_element(answers.begin(), answers.end());
  }
  rep.sync_answers_counted = answers.size();
  for (hal::LineLog* log : {&bus_log, &telemetry, &poses})
    if (const std::string e = log->close(); !e.empty()) throw std::runtime_error(e);
  if (logging) {
    if (o.plots)
      run_plot_tool({o.out_dir + "/telemetry.csv",
                     o.out_dir + "/realtime.png",
                     "--x",
                     "t",
                     "--xlabel",
                     "t (s)",
                     "--title",
                     "hip-sim (real time): plant seen by the drives",
                     "--panel",
                     "link angle (rad)=theta1,theta2,theta3",
                     "--panel",
                     "motor torque (N mm)=taum1,taum2,taum3",
                     "--panel",
                     "orientation (rad)=q1,q2,q3",
                     "--scale",
                     "taum1=1000",
                     "--scale",
                     "taum2=1000",
                     "--scale",
                     "taum3=1000"});
  }
  return rep;
}

}  // namespace hip::sim::runner
