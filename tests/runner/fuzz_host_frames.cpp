// tests/runner/fuzz_host_frames.cpp: a deterministic random-frame campaign against the host
// protocol (firmware/app/host_frame_check.hpp) in the lockstep closed loop: the controller node,
// three emulated EPOS4 drives and the plant, with junk frames put on the bus from an extra
// endpoint, as a foreign node or a confused tool would. Junk: random identifiers in the host range
// 0x680-0x6BF, random length 0-8, random payload, 1 in 16 extended, 1 in 16 remote.
//
//   fuzz_host_frames SEED FRAMES [FRAMES_PER_CYCLE]
//
// One junk frame per period by default: the host traffic the bus budget allows for
// (host_server.hpp). Two per period load the bus past what the cyclic exchange tolerates (a junk
// frame that has the medium when a SYNC or TPDO is due delays it by up to a frame time), and the
// controller then latches feedback_missing: a bus load fact, not a protocol one.
//
// Two runs from the same seed, one quiet and one with the junk, boot to ready (the mechanism on its
// home lock), are enabled by a deliberate command and hold the joint. Asserted: with junk the joint
// strays from its power-up pose at most kExtraExcursion further than in the quiet run; no fault is
// latched (controller and drives) and the mode is the quiet run's; and the gate's counters account
// for every junk frame: an oracle classifies each frame as the gate must (extended, remote, unknown
// identifier, wrong length, bad check byte, admitted upload piece), and every counter equals its
// oracle count. A junk frame whose random check byte happens to be right (1 in 256 of the checked
// frames of the right length) is admitted and printed: it is indistinguishable from a deliberate
// frame; the decoders' own value checks then stand between it and the joint.
// Exit 0 = every assertion held; 1 = one failed (named on stderr); 2 = bad arguments.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#include "firmware/app/host_frame_check.hpp"
#include "firmware/app/host_frame_tap.hpp"
#include "firmware/control/default_config.hpp"
#include "firmware/control/fault_codes.hpp"
#include "firmware/control/mode_machine.hpp"
#include "firmware/model/default_parameters.hpp"
#include "sim/runner/lockstep_runner.hpp"

namespace {

using namespace hip;
namespace host = hip::app::host;

// rad: how much further than in the quiet run the joint may stray from its power-up pose. The
// holding joint wanders by itself (the quiet run's excursion, printed), and junk takes bus time
// (a cyclic frame may wait for one junk frame to end), so the two runs differ cycle by cycle in
// the wander; a junk-started motion (the failure looked for) would add tens of mrad.
constexpr double kExtraExcursion = 5e-4;
constexpr long kEnablingCycles = 100;  // the modes may differ this long after the enable

struct Oracle {
  std::uint64_t extended = 0, remote = 0, unknown_id = 0, wrong_length = 0, bad_check = 0,
                admitted = 0;
  std::uint64_t duplicate = 0, pieces = 0, check_passed = 0;
};

sim::runner::LockstepOptions options(std::uint64_t seed) {
  sim::runner::LockstepOptions o;
  o.plant_parameters = model::default_parameters<double>();
  o.controller = control::default_controller_config<double>(o.plant_parameters);
  o.seed = seed;
  o.record_bus = false;
  o.record_telemetry = false;
  return o;
}

hal::CanFrame junk(std::mt19937_64& rng) {
  hal::CanFrame f;
  f.id = app::kHostIdFirst +
         static_cast<std::uint32_t>(rng() % (app::kHostIdLast - app::kHostIdFirst + 1));
  f.len = static_cast<std::uint8_t>(rng() % 9);
  for (auto& b : f.data) b = static_cast<std::uint8_t>(rng());
  f.extended = rng() % 16 == 0;
  f.rtr = !f.extended && rng() % 16 == 0;
  if (f.rtr) f.data = {};
  return f;
}

// HostCommand's seq already admitted (the deliberate enable's, set by main); other identifiers get
// a right check byte by chance so rarely that a repeat among them is not modelled (the run fails
// then, on the counters, and says so).
int seen_command_seq = -1;

void classify(const hal::CanFrame& f, Oracle& o) {
  if (f.extended) return void(++o.extended);
  if (f.rtr) return void(++o.remote);
  const host::Message* m = host::find_message(f.id);
  if (m == nullptr || m->sender != host::Node::kHost) return void(++o.unknown_id);
  if (f.len != m->length) return void(++o.wrong_length);
  const host::Signal* c = host::check_signal(*m);
  if (c == nullptr) {
    ++o.pieces;
    return void(++o.admitted);
  }
  if (f.data[c->start_byte] != host::frame_check(f.id, f.data.data(), c->start_byte))
    return void(++o.bad_check);
  if (f.id == host::id::kCommand && f.data[1] == seen_command_seq && f.data[0] != 4)
    return void(++o.duplicate);
  if (f.id == host::id::kCommand) seen_command_seq = f.data[1];
  ++o.check_passed;
  ++o.admitted;
  std::fprintf(stderr, "note: a junk frame with a right check byte: id 0x%03X data", f.id);
  for (int i = 0; i < f.len; ++i) std::fprintf(stderr, " %02X", f.data[i]);
  std::fprintf(stderr, "\n");
}

int fail(const std::string& what) {
  std::fprintf(stderr, "fuzz_host_frames: FAILED: %s\n", what.c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3 || argc > 4) {
    std::fprintf(stderr, "usage: fuzz_host_frames SEED FRAMES [FRAMES_PER_CYCLE]\n");
    return 2;
  }
  char* end = nullptr;
  const unsigned long long seed = std::strtoull(argv[1], &end, 10);
  if (*end != '\0') return std::fprintf(stderr, "SEED '%s': expected an integer\n", argv[1]), 2;
  const long frames = std::strtol(argv[2], &end, 10);
  if (*end != '\0' || frames < 1)
    return std::fprintf(stderr, "FRAMES '%s': expected a positive integer\n", argv[2]), 2;
  const long per_cycle = argc == 4 ? std::strtol(argv[3], &end, 10) : 1;
  if (argc == 4 && (*end != '\0' || per_cycle < 1 || per_cycle > 16))
    return std::fprintf(stderr, "FRAMES_PER_CYCLE '%s': expected 1..16\n", argv[3]), 2;

  try {
    sim::runner::LockstepRunner quiet(options(seed)), noisy(options(seed));
    hal::CanBus& junk_port = noisy.add_foreign_node();
    const host::GateCounters before = noisy.node().host().gate().counters();

    std::mt19937_64 rng(seed);
    Oracle o;
    const long cycles = (frames + per_cycle - 1) / per_cycle;
    // From power-up: boot, configuration and ready (the mechanism on its home lock) for the first
    // 30 %, then a deliberate enable, and enabled, holding, for the rest.
    const long enable_at = cycles * 3 / 10;
    const std::uint8_t enable_seq = 0;  // the lockstep host numbers its frames from 0
    long sent = 0;
    const Eigen::Vector3d q0 = quiet.plant().q();
    double quiet_exc = 0, noisy_exc = 0;  // rad, the largest |q - q0| component
    for (long k = 0; k < cycles; ++k) {
      for (auto* r : {&quiet, &noisy}) {
        if (k == enable_at) {
          if (r->node().controller().mode() != control::Mode::kReady)
            return fail("not ready when the enable is due");
          r->host().command(control::CommandType::kEnable);
        }
        if (k == enable_at) seen_command_seq = enable_seq;
      }
      for (long j = 0; j < per_cycle && sent < frames; ++j, ++sent) {
        hal::CanFrame f = junk(rng);
        // After the enable, 1 in 16 frames is that very enable frame again (a replay: refused as
        // a repeat) and 1 in 16 is it with one bit flipped (refused by its check byte).
        const unsigned kind = static_cast<unsigned>(rng() % 16);
        if (k > enable_at && kind < 2) {
          f = host::command_frame(host::Command::kEnable, enable_seq);
          if (kind == 1) f.data[rng() % f.len] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
        }
        classify(f, o);
        if (junk_port.send(f) != hal::SendStatus::kOk)
          return fail("the junk endpoint could not send");
      }
      quiet.cycle();
      noisy.cycle();
      if (std::getenv("FUZZ_DEBUG") && k % 100 == 0)
        std::fprintf(stderr, "k %ld mode q %s n %s faults q %zu n %zu q %.4f %.4f %.4f\n", k,
                     std::string(control::mode_name(quiet.node().controller().mode())).c_str(),
                     std::string(control::mode_name(noisy.node().controller().mode())).c_str(),
                     (size_t)quiet.node().controller().supervisor().count(),
                     (size_t)noisy.node().controller().supervisor().count(), quiet.plant().q()[0],
                     quiet.plant().q()[1], quiet.plant().q()[2]);
      quiet_exc = std::max(quiet_exc, (quiet.plant().q() - q0).cwiseAbs().maxCoeff());
      noisy_exc = std::max(noisy_exc, (noisy.plant().q() - q0).cwiseAbs().maxCoeff());
      // Enabling takes the drives a few cycles, more or fewer as junk delays their frames.
      const bool enabling = k >= enable_at && k < enable_at + kEnablingCycles;
      if (!enabling && noisy.node().controller().mode() != quiet.node().controller().mode())
        return fail("cycle " + std::to_string(k) + ": mode " +
                    std::string(control::mode_name(noisy.node().controller().mode())) +
                    " with junk, " +
                    std::string(control::mode_name(quiet.node().controller().mode())) + " without" +
                    (noisy.node().controller().supervisor().count()
                         ? std::string(" (fault ") +
                               std::string(control::fault_name(
                                   noisy.node().controller().supervisor().fault(0).code)) +
                               ")"
                         : std::string()));
    }
    quiet.run(20);  // the host frames of the last cycles decoded
    noisy.run(20);

    const auto& sup = noisy.node().controller().supervisor();
    if (sup.count() != 0 || quiet.node().controller().supervisor().count() != 0)
      return fail(std::string("a fault is latched: ") +
                  std::string(control::fault_name(
                      sup.count() ? sup.fault(0).code
                                  : quiet.node().controller().supervisor().fault(0).code)));
    for (int i = 0; i < 3; ++i) {
      if (noisy.drive(i).state() != quiet.drive(i).state())
        return fail("drive " + std::to_string(i + 1) + " is not in the quiet run's state");
    }
    if (noisy.node().controller().mode() != control::Mode::kEnabled)
      return fail("not enabled at the end");

    const host::GateCounters& c = noisy.node().host().gate().counters();
    auto delta = [](std::uint64_t now, std::uint64_t then) { return now - then; };
    const std::uint64_t ext = delta(c.extended, before.extended),
                        rtr = delta(c.remote, before.remote),
                        unk = delta(c.unknown_id, before.unknown_id),
                        dlc = delta(c.wrong_length, before.wrong_length),
                        bad = delta(c.bad_check, before.bad_check),
                        dup = delta(c.duplicate, before.duplicate),
                        adm = delta(c.admitted, before.admitted),
                        stray = delta(c.stray_pieces, before.stray_pieces);
    std::printf(
        "fuzz_host_frames: seed %llu, %ld junk frames in %ld cycles: extended %llu, remote %llu, "
        "unknown id %llu, "
        "wrong length %llu, bad check %llu, repeated seq %llu, admitted %llu (upload pieces %llu, "
        "stray %llu; "
        "check byte right by chance %llu); pose excursion %.3g rad with junk, %.3g rad quiet\n",
        seed, sent, cycles, (unsigned long long)ext, (unsigned long long)rtr,
        (unsigned long long)unk, (unsigned long long)dlc, (unsigned long long)bad,
        (unsigned long long)dup, (unsigned long long)adm, (unsigned long long)o.pieces,
        (unsigned long long)stray, (unsigned long long)o.check_passed, noisy_exc, quiet_exc);
    // The deliberate enable is admitted too (local frames pass the same gate).
    const std::uint64_t deliberate = 1;
    if (ext != o.extended)
      return fail("extended counter " + std::to_string(ext) + ", oracle " +
                  std::to_string(o.extended));
    if (rtr != o.remote)
      return fail("remote counter " + std::to_string(rtr) + ", oracle " + std::to_string(o.remote));
    if (unk != o.unknown_id)
      return fail("unknown-id counter " + std::to_string(unk) + ", oracle " +
                  std::to_string(o.unknown_id));
    if (dlc != o.wrong_length)
      return fail("wrong-length counter " + std::to_string(dlc) + ", oracle " +
                  std::to_string(o.wrong_length));
    if (bad != o.bad_check)
      return fail("bad-check counter " + std::to_string(bad) + ", oracle " +
                  std::to_string(o.bad_check));
    if (dup != o.duplicate)
      return fail("repeated-seq counter " + std::to_string(dup) + ", oracle " +
                  std::to_string(o.duplicate));
    if (adm != o.admitted + deliberate)
      return fail("admitted " + std::to_string(adm) + ", oracle " +
                  std::to_string(o.admitted + deliberate));
    if (stray != o.pieces)
      return fail("stray pieces " + std::to_string(stray) + ", oracle " + std::to_string(o.pieces));
    if (ext + rtr + unk + dlc + bad + dup + adm != static_cast<std::uint64_t>(sent) + deliberate)
      return fail("the counters do not add up to the frames sent");
    if (!(noisy_exc <= quiet_exc + kExtraExcursion))
      return fail("the joint moved: " + std::to_string(noisy_exc) +
                  " rad from its power-up pose with junk, " + std::to_string(quiet_exc) +
                  " rad quiet");
    return 0;
  } catch (const std::exception& e) {
    return fail(e.what());
  }
}
