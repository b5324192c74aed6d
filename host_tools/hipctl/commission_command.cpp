// host_tools/hipctl/commission_command.cpp: `hipctl commission`, the per-axis checks before the
// first enable of a new or rewired rig. hipctl talks to the drives directly over SDO (CiA 301
// 7.2.4, as `hipctl sdo` / `config` do), so the controller must not own them: the command first
// listens for the controller's heartbeat (node 127) and refuses while it is running.
//
// Per axis (drive node N drives motor N, theta_N of eq. 1):
//   1. configure: the controller's own start-up table (firmware/canopen/drive_config.hpp, built
//      from the same parameter file) through SDO, in NMT pre-operational: the identity is read and
//      compared first (1000 CiA 402 servo drive, 1018:01 maxon, 1018:02 EPOS4) and a mismatch
//      stops before anything is written; every write is read back.
//   2. a torque pulse pair in CST (6060 = 10): +tau for T, then -tau until the drive's velocity
//      (606C) reaches zero (at most 1.5 T), then 0 and disable. The second half brings the rotor
//      back to rest, so the axis moves about tau T^2 / J and does not run away; every exit path
//      writes 6071 = 0 and shuts the drive down.
//   3. the checks, each refusing with the axis and what to change:
//      polarity   the encoder (6064) must move the way the torque pushes (positive torque,
//                 positive counts). A disagreement is a wiring fault (motor leads or encoder
//                 channels A/B swapped): 3000:04 bit 0 turns the whole axis and cannot fix it.
//      torque     the current the drive measures (30D1:01) against the current the commanded
//                 torque needs through the motor's torque constant, tau / kt, with tau taken as
//                 the per mille of 6076 the drive reads back: a ratio off by more than
//                 kTorqueTolerance means 6076 or 3001:05 do not mean what the master assumes.
//      resolution under a constant torque from rest, theta = w^2 / (2 a) with a = i kt / J (the
//                 measured current i). The drive sees theta and w through the encoder at its
//                 configured 4 x 3010:01 counts per turn, both scaled by k = fitted / configured
//                 resolution, so k = w_d^2 / (2 a theta_d) from its own 606C and 6064, read late
//                 in the first half (6064 before and after 606C, their mean taken). No clock of
//                 the host enters: a host or emulator that stalls changes how far the axis moves,
//                 not the result. J is the rotor's inertia (the RE 40 alone by default: commission
//                 with the motors uncoupled, or give --inertia for the axis as mounted); friction
//                 reads as a k slightly below 1, so the pulse is kept well above it.
//   4. with --store, on success of every axis: 1010:01 = "save" on each drive, so the drives keep
//      the configuration across power cycles (CiA 301 7.5.2.13).
#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "firmware/app/node_config.hpp"
#include "firmware/canopen/cia301.hpp"
#include "firmware/canopen/cia402.hpp"
#include "firmware/canopen/drive_config.hpp"
#include "firmware/canopen/nmt.hpp"
#include "firmware/port/linux/cli_checks.hpp"
#include "hal/linux/monotonic_clock.hpp"
#include "host_tools/hipctl/bus_arg.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/commands.hpp"
#include "host_tools/hipctl/model_io.hpp"
#include "host_tools/hipctl/sdo_session.hpp"

namespace hip::tools {

namespace {

namespace od = canopen::od;

constexpr const char* kExitCodes =
    "Exit codes: 0 every axis passed (and was stored with --store), 1 an axis refused (the line "
    "names it and what to change), an identity mismatch, an SDO abort or no answer, or the "
    "controller owns the drives, 2 bad input.";

constexpr double kRe40RotorInertia = 142e-7;   // kg m^2, the RE 40 rotor alone (datasheet)
constexpr double kTorqueTolerance = 0.10;      // measured / expected current
constexpr double kResolutionTolerance = 0.15;  // k, the fitted / configured resolution
constexpr double kBracket = 1.06;              // the second 6064 read over the first, at most
constexpr int kPulseAttempts = 3;              // pulses tried until one is read tightly enough
constexpr std::int64_t kMinMotionCounts = 8;   // less: the axis did not move (blocked, unpowered)

struct Args {
  std::string bus = kDefaultBus;
  std::string nodes = "1,2,3";
  std::string params;
  double torque_mNm = 15.0;
  double pulse_ms = 60.0;
  double inertia = kRe40RotorInertia;
  double listen_s = 0.3;
  double timeout = 0.5;
  bool store = false;
};

std::vector<canopen::NodeId> parse_node_list(const std::string& text) {
  std::vector<canopen::NodeId> nodes;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t comma = std::min(text.find(',', pos), text.size());
    const canopen::NodeId n = parse_node_id(text.substr(pos, comma - pos));
    if (std::find(nodes.begin(), nodes.end(), n) != nodes.end()) {
      throw BadInput(fmt::format("--nodes: node {} given twice", n));
    }
    nodes.push_back(n);
    pos = comma + 1;
  }
  return nodes;
}

std::vector<std::uint8_t> le_bytes(std::uint32_t v, std::size_t size) {
  std::vector<std::uint8_t> b(size);
  for (std::size_t i = 0; i < size; ++i) b[i] = static_cast<std::uint8_t>(v >> (8 * i));
  return b;
}

std::int64_t as_signed(const std::vector<std::uint8_t>& d) {
  std::uint64_t u = 0;
  for (std::size_t i = 0; i < d.size() && i < 8; ++i) u |= std::uint64_t{d[i]} << (8 * i);
  if (!d.empty() && d.size() < 8 && (d.back() & 0x80)) u |= ~std::uint64_t{0} << (8 * d.size());
  return static_cast<std::int64_t>(u);
}

// Blocking SDO helpers that turn an abort or a missing answer into a Failure naming the axis.
class Axis {
 public:
  Axis(hal::CanBus& bus, canopen::NodeId node, double timeout)
      : node_(node), sdo_(bus, node, timeout) {}
  canopen::NodeId node() const { return node_; }
  std::string name() const { return fmt::format("axis {} (node {})", node_, node_); }

  std::vector<std::uint8_t> read_raw(canopen::ObjectAddress a) {
    const SdoOutcome r = sdo_.read(a);
    if (!r.ok) throw Failure(fmt::format("{}: {}", name(), r.error));
    return r.data;
  }
  std::uint32_t read_u32(canopen::ObjectAddress a) {
    const auto d = read_raw(a);
    std::uint32_t v = 0;
    for (std::size_t i = 0; i < d.size() && i < 4; ++i) v |= std::uint32_t{d[i]} << (8 * i);
    return v;
  }
  std::int64_t read_signed(canopen::ObjectAddress a) { return as_signed(read_raw(a)); }
  void write(canopen::ObjectAddress a, std::uint32_t v, std::size_t size) {
    const SdoOutcome r = sdo_.write(a, le_bytes(v, size));
    if (!r.ok) throw Failure(fmt::format("{}: {}", name(), r.error));
  }
  // A write whose failure is only reported (the clean-up after another failure).
  bool try_write(canopen::ObjectAddress a, std::uint32_t v, std::size_t size) {
    return sdo_.write(a, le_bytes(v, size)).ok;
  }

 private:
  canopen::NodeId node_;
  SdoSession sdo_;
};

// The controller's heartbeat (0x700 + its node id) on the bus means it owns the drives.
void refuse_if_controller_runs(hal::CanBus& bus, canopen::NodeId controller, double listen_s) {
  const hal::Clock& clock = hal::monotonic_clock();
  const hal::Nanos end = clock.now() + static_cast<hal::Nanos>(listen_s * 1e9);
  hal::CanFrame f;
  while (clock.now() < end) {
    const hal::RecvResult r = bus.receive(f, end);
    if (r.status == hal::RecvStatus::kFrame && !f.extended &&
        f.id == canopen::cob::kHeartbeat + controller) {
      throw Failure(fmt::format(
          "the controller (node {}) is running and owns the drives: stop hip-firmware or the MCU "
          "before commissioning",
          controller));
    }
    if (r.status == hal::RecvStatus::kDown || r.status == hal::RecvStatus::kIoError) {
      throw Failure(fmt::format("bus '{}': receive failed", bus.name()));
    }
  }
}

// Step 1: the start-up table, identity first.
std::size_t configure(Axis& ax, const canopen::ConfigTable& table) {
  std::size_t written = 0;
  for (std::size_t i = 0; i < table.count; ++i) {
    const canopen::ConfigStep& s = table.steps[i];
    const std::uint32_t mask = s.size >= 4 ? 0xFFFFFFFFu : (1u << (8 * s.size)) - 1u;
    if (s.check_only) {
      const std::uint32_t v = ax.read_u32(s.object) & mask;
      if (v != (s.value & mask)) {
        throw Failure(fmt::format(
            "{}: drive identity mismatch: {} reads 0x{:08X}, expected 0x{:08X} (device type CiA "
            "402 "
            "servo 0x{:08X}, maxon vendor 0x{:08X}, EPOS4 product 0x{:08X}); nothing was written",
            ax.name(), format_object_address(s.object), v, s.value & mask,
            canopen::kDeviceTypeCia402Servo, canopen::kMaxonVendorId, canopen::kEpos4ProductCode));
      }
      continue;
    }
    ax.write(s.object, s.value, s.size);
    const std::uint32_t back = ax.read_u32(s.object) & mask;
    if (back != (s.value & mask)) {
      throw Failure(fmt::format("{}: {} reads back {} after writing {}", ax.name(),
                                format_object_address(s.object), back, s.value & mask));
    }
    ++written;
  }
  return written;
}

struct PulseResult {
  std::int64_t start = 0, middle = 0, end = 0;  // 6064
  std::int64_t before_w = 0, after_w = 0;       // 6064 read just before and after 606C
  std::int64_t velocity_rpm = 0;                // 606C late in the first half
  bool bracketed = false;                       // the two 6064 reads lie close around 606C
  double current_A = 0;                         // 30D1:01 during the first half
  double t1 = 0, t2 = 0;                        // s, the halves as the host timed them
  double rated_Nm = 0;                          // 6076 read back
  std::int16_t per_mille = 0;
  std::int64_t counts_per_turn = 0;
};

double seconds_since(hal::Nanos t0) {
  return static_cast<double>(hal::monotonic_clock().now() - t0) * 1e-9;
}

void sleep_until(hal::Nanos t) {
  const hal::Nanos now = hal::monotonic_clock().now();
  if (t > now) std::this_thread::sleep_for(std::chrono::nanoseconds(t - now));
}

// Step 2. Enables in CST through SDO (controlword 6 / 7 / F), pulses, and always ends with 6071 = 0
// and the power stage off (shutdown), also when a write in between fails.
PulseResult torque_pulse(Axis& ax, double torque_Nm, double half_s) {
  PulseResult p;
  p.rated_Nm = static_cast<double>(ax.read_u32(od::kMotorRatedTorque)) * 1e-6;
  p.counts_per_turn = 4 * static_cast<std::int64_t>(ax.read_u32(od::kEncoderPulses));
  if (p.rated_Nm <= 0) throw Failure(fmt::format("{}: 6076 motor rated torque is 0", ax.name()));
  const double pm = std::round(torque_Nm / p.rated_Nm * 1000.0);
  if (pm < 1 || pm > 1000) {
    throw Failure(
        fmt::format("{}: {} mNm is {} per mille of the drive's rated {} mNm (1..1000 allowed)",
                    ax.name(), torque_Nm * 1e3, pm, p.rated_Nm * 1e3));
  }
  p.per_mille = static_cast<std::int16_t>(pm);
  struct Off {  // the pulse ends here whatever happens
    Axis& ax;
    ~Off() {
      ax.try_write(od::kTargetTorque, 0, 2);
      ax.try_write(od::kControlword, canopen::cia402::cw::kShutdown, 2);
    }
  } off{ax};
  ax.write(od::kTargetTorque, 0, 2);
  ax.write(od::kModesOfOperation,
           static_cast<std::uint8_t>(canopen::cia402::Mode::kCyclicSyncTorque), 1);
  ax.write(od::kControlword, canopen::cia402::cw::kDisableVoltage, 2);
  ax.write(od::kControlword, canopen::cia402::cw::kFaultResetCmd, 2);  // clears an old fault (edge)
  ax.write(od::kControlword, canopen::cia402::cw::kShutdown, 2);
  ax.write(od::kControlword, canopen::cia402::cw::kSwitchOnCmd, 2);
  ax.write(od::kControlword, canopen::cia402::cw::kEnableOperationCmd, 2);
  std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const auto status = static_cast<std::uint16_t>(ax.read_u32(od::kStatusword));
  const canopen::cia402::State st = canopen::cia402::decode_state(status);
  if (st != canopen::cia402::State::kOperationEnabled) {
    const auto code = static_cast<std::uint16_t>(ax.read_u32(od::kErrorCode));
    throw Failure(
        fmt::format("{}: the drive did not enable (state {}, error 0x{:04X} {}): check 6402 motor "
                    "type and 3000:01 sensors against the fitted motor, supply and STO",
                    ax.name(), canopen::cia402::state_name(st), code, canopen::emcy_name(code)));
  }
  p.start = ax.read_signed(od::kPositionActual);
  const auto pulse = [&](std::int16_t v) {
    ax.write(od::kTargetTorque, static_cast<std::uint16_t>(v), 2);
  };
  pulse(p.per_mille);
  const hal::Nanos t0 = hal::monotonic_clock().now();
  sleep_until(t0 + static_cast<hal::Nanos>(half_s * 0.5e9));
  p.current_A = static_cast<double>(ax.read_signed(od::kCurrentActualAveraged)) * 1e-3;
  sleep_until(t0 + static_cast<hal::Nanos>(half_s * 0.85e9));
  // 6064, 606C, 6064 again; a late host spreads the two positions apart, so the triple is read
  // again (while the torque is still on, up to 1.3x the half) until they bracket 606C tightly.
  const hal::Nanos read_end = t0 + static_cast<hal::Nanos>(half_s * 1.3e9);
  do {
    p.before_w = ax.read_signed(od::kPositionActual);
    p.velocity_rpm = ax.read_signed(od::kVelocityActual);
    p.after_w = ax.read_signed(od::kPositionActual);
  } while (static_cast<double>(p.after_w - p.start) >
               kBracket * static_cast<double>(p.before_w - p.start) &&
           p.before_w > p.start && hal::monotonic_clock().now() < read_end);
  p.bracketed = p.before_w > p.start && static_cast<double>(p.after_w - p.start) <=
                                            kBracket * static_cast<double>(p.before_w - p.start);
  pulse(static_cast<std::int16_t>(-p.per_mille));
  p.t1 = seconds_since(t0);
  const hal::Nanos t1 = hal::monotonic_clock().now();
  p.middle = ax.read_signed(od::kPositionActual);
  // Brake until the drive reports the rotor at rest or reversing (606C), at most 1.5x the first
  // half: ended by the drive's own speed, a late host does not drive the axis backwards for long.
  const hal::Nanos brake_end = t1 + static_cast<hal::Nanos>(p.t1 * 1.5e9);
  const std::int64_t moving = p.velocity_rpm;
  while (hal::monotonic_clock().now() < brake_end) {
    const std::int64_t w = ax.read_signed(od::kVelocityActual);
    if (moving == 0 || (moving > 0 ? w <= 0 : w >= 0)) break;
  }
  pulse(0);
  p.t2 = seconds_since(t1);
  ax.write(od::kControlword, canopen::cia402::cw::kShutdown, 2);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  p.end = ax.read_signed(od::kPositionActual);
  return p;
}

struct Verdict {
  bool ok = true;
  std::string line;  // the axis's report
  std::string fix;   // what to change (refusals)
};

// Step 3.
Verdict judge(const Axis& ax, const PulseResult& p, double kt, double inertia,
              double expected_cpt) {
  Verdict v;
  const double torque = p.per_mille * 1e-3 * p.rated_Nm;
  const std::int64_t first = p.middle - p.start;
  const std::int64_t total = p.end - p.start;
  const std::string pulse = fmt::format("{:+.2f} mNm for {:.1f} ms then {:+.2f} mNm for {:.1f} ms",
                                        torque * 1e3, p.t1 * 1e3, -torque * 1e3, p.t2 * 1e3);
  if (std::llabs(first) < kMinMotionCounts) {
    v.ok = false;
    v.fix = fmt::format(
        "{}: the axis did not move ({} counts under {}): free the rotor, check the motor "
        "leads and the encoder cable, or raise --torque",
        ax.name(), first, pulse);
    return v;
  }
  if (first < 0) {
    v.ok = false;
    v.fix = fmt::format(
        "{}: motor and encoder polarity disagree: {} moved the encoder {} counts: swap the "
        "motor leads or the encoder channels A and B (whichever turns the link against its "
        "positive sense of eq. 1; 3000:04 bit 0 turns the whole axis and does not fix this)",
        ax.name(), pulse, first);
    return v;
  }
  const double expected_A = torque / kt;
  const double torque_ratio = p.current_A / expected_A;
  if (std::abs(torque_ratio - 1.0) > kTorqueTolerance) {
    v.ok = false;
    v.fix = fmt::format(
        "{}: torque scaling wrong: {} per mille of 6076 = {:.1f} mNm should draw {:.3f} A "
        "through kt = {:.1f} mNm/A, the drive measured {:.3f} A ({:.2f}x): the drive's rated "
        "torque is {:.2f}x what 6076 says: check 6076 (uNm) = 3001:01 (mA) x 3001:05 "
        "(uNm/A) / 1000 and 3001:05 against the motor's kt",
        ax.name(), p.per_mille, torque * 1e3, expected_A, kt * 1e3, p.current_A, torque_ratio,
        torque_ratio);
    return v;
  }
  if (!p.bracketed) {
    v.ok = false;
    v.fix = fmt::format(
        "{}: encoder resolution not measured: the host read 6064 / 606C / 6064 too slowly "
        "(positions {} and {} counts around 606C) in {} attempts: run again on a less loaded host",
        ax.name(), p.before_w - p.start, p.after_w - p.start, kPulseAttempts);
    return v;
  }
  const double accel = p.current_A * kt / inertia;  // rad/s^2, the shaft's
  const double cpt = static_cast<double>(p.counts_per_turn);
  const double theta_d =
      (static_cast<double>(p.before_w + p.after_w) / 2 - static_cast<double>(p.start)) * 2 * M_PI /
      cpt;
  const double w_d = static_cast<double>(p.velocity_rpm) * 2 * M_PI / 60;
  const double k = theta_d > 0 ? w_d * w_d / (2 * accel * theta_d) : 0.0;
  if (std::abs(k - 1.0) > kResolutionTolerance) {
    v.ok = false;
    v.fix = fmt::format(
        "{}: encoder resolution mismatch: at {:.0f} rpm after {:.3f} rad (as the drive counts at "
        "4 x 3010:01 = {} counts/turn) the rotor accelerated at {:.0f} rad/s^2 instead of the "
        "{:.0f} its current gives ({:.2f}x): the encoder has about {:.0f} counts/turn; set "
        "3010:01 to its pulses per turn (the parameter file says {:.0f} counts/turn) or check "
        "--inertia ({:.3g} kg m^2)",
        ax.name(), static_cast<double>(p.velocity_rpm), theta_d, p.counts_per_turn,
        w_d * w_d / (2 * theta_d), accel, k, k * cpt, expected_cpt, inertia);
    return v;
  }
  v.line = fmt::format(
      "{}: ok: polarity +{} counts under {}; torque {:.3f} A of {:.3f} A ({:.2f}x); "
      "resolution {:.2f}x of {} counts/turn ({:.0f} rpm after {} counts); back at rest {:+} counts",
      ax.name(), first, pulse, p.current_A, expected_A, torque_ratio, k, p.counts_per_turn,
      static_cast<double>(p.velocity_rpm), (p.before_w + p.after_w) / 2 - p.start, total);
  return v;
}

void run_commission(const Args& a) {
  const std::vector<canopen::NodeId> nodes = parse_node_list(a.nodes);
  const model::Parameters<double> params = load_parameters_or_default(a.params);
  const app::NodeConfig nc = app::make_node_config(params);
  const canopen::DriveConfigParams& dp = nc.master.drive_params;
  const double kt = static_cast<double>(params.motor.torque_constant);
  const double rated_mNm = static_cast<double>(dp.rated_torque_uNm()) * 1e-3;
  if (const double pm = std::round(a.torque_mNm / rated_mNm * 1000.0); pm < 1 || pm > 1000) {
    throw BadInput(
        fmt::format("--torque: {} mNm is {} per mille of the rated {} mNm (1..1000 allowed)",
                    a.torque_mNm, pm, rated_mNm));
  }
  auto bus = open_bus_or_throw(a.bus);

  refuse_if_controller_runs(*bus, dp.controller_node, a.listen_s);
  std::vector<std::string> refusals;
  for (canopen::NodeId n : nodes) {
    Axis ax(*bus, n, a.timeout);
    if (canopen::send_nmt(*bus, canopen::NmtCommand::kEnterPreOperational, n) !=
        hal::SendStatus::kOk) {
      throw Failure(fmt::format("bus '{}': send failed", a.bus));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const canopen::ConfigTable table = canopen::build_drive_config(dp, n);
    if (table.overflow) throw Failure("the drive configuration table overflows kMaxConfigSteps");
    const std::size_t written = configure(ax, table);
    fmt::print("{}: identity maxon EPOS4 ok; {} objects configured and read back\n", ax.name(),
               written);
    PulseResult p;
    for (int attempt = 0; attempt < kPulseAttempts; ++attempt) {
      p = torque_pulse(ax, a.torque_mNm * 1e-3, a.pulse_ms * 1e-3);
      if (p.bracketed || p.before_w <= p.start) break;  // a polarity fault needs no second pulse
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    const Verdict v =
        judge(ax, p, kt, a.inertia, static_cast<double>(params.encoder.counts_per_turn));
    if (v.ok) {
      fmt::print("{}\n", v.line);
    } else {
      fmt::print("{}: REFUSED\n", ax.name());
      refusals.push_back(v.fix);
    }
  }
  if (!refusals.empty()) {
    std::string all;
    for (const std::string& r : refusals) all += (all.empty() ? "" : "; ") + r;
    throw Failure(fmt::format("commissioning refused, do not enable: {}", all));
  }
  if (a.store) {
    for (canopen::NodeId n : nodes) {
      Axis ax(*bus, n, a.timeout);
      ax.write(od::kStoreParameters, canopen::kSaveSignature, 4);
    }
    fmt::print(
        "stored on the drives (1010:01 \"save\"): they keep this configuration across power "
        "cycles\n");
  }
  fmt::print("commissioned: {} axis(es) passed\n", nodes.size());
}

}  // namespace

void add_commission_command(CLI::App& app) {
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("commission",
                                 "per-axis drive configuration, polarity, torque scaling and "
                                 "encoder checks before the first enable");
  cmd->add_option("--bus", a->bus, kBusHelp)->capture_default_str();
  cmd->add_option("--nodes", a->nodes, "drive node ids, comma-separated (node N drives motor N)")
      ->capture_default_str();
  cmd->add_option("--params", a->params, "parameter file (TOML): motor, encoder, current limit");
  cmd->add_option("--torque", a->torque_mNm, "pulse torque in mNm")
      ->capture_default_str()
      ->check(port::finite_in(0.1, 500.0));
  cmd->add_option("--pulse-ms", a->pulse_ms, "length of each half of the pulse pair in ms")
      ->capture_default_str()
      ->check(port::finite_in(5.0, 500.0));
  cmd->add_option("--inertia", a->inertia,
                  "inertia on the motor shaft in kg m^2 (default: the RE 40 rotor alone)")
      ->capture_default_str()
      ->check(port::finite_in(1e-7, 10.0));
  cmd->add_option("--timeout", a->timeout, "seconds to wait for each SDO answer")
      ->capture_default_str()
      ->check(port::timeout_seconds());
  cmd->add_flag("--store", a->store,
                "on success store the configuration on every drive (1010:01 \"save\")");
  cmd->footer(kExitCodes);
  cmd->callback([a] { run_commission(*a); });
}

}  // namespace hip::tools
