// sim/epos/epos_sim_main.cpp: `epos-sim`, emulated EPOS4 drives on any bus, on their own.
//
//   epos-sim --bus BUS [--nodes 1,2,3]     BUS: socketcan:IF | udp[:GROUP:PORT] | virtual:NAME
//   epos-sim --write-eds FILE              the emulator's EDS (CiA 306), then exit
//   --store FILE        non-volatile memory of the drives (1010 "save" / 1011 "load"), kept in FILE
//                       (parameter_store.hpp); a corrupt FILE is refused (exit 2)
//   --fitted-motor dc   the motors are brushed DC (RE 40): enabling with 6402 != 1 or with Hall
//                       sensors in 3000:01 raises the parameter error (default: any 6402 works)
//   --miswire NODE:WHAT a wiring mistake on one drive (drive_wiring.hpp), repeatable: WHAT is
//                       reversed-motor, reversed-encoder, encoder-counts=N (the fitted encoder's
//                       quadrature counts per turn) or rated-torque=F (the drive delivers F x the
//                       current 6076 asks for)
//
// Each node gets its own bus endpoint (so the drives see each other's frames, as on a wire) and a
// SimpleMotor. The drives and motors step in real time at 10 kHz on absolute CLOCK_MONOTONIC
// deadlines (start + k * 100 us); between two steps the loop waits on the bus (the first node's
// endpoint: every frame on the bus reaches it) until the next step is due, and a frame that
// arrives is handed to the drives at once, so a SYNC is answered with its TPDOs within the wake-up
// latency, as a real EPOS4 answers within microseconds. Sleeping to each 100 us tick and then
// polling would make a SYNC wait up to a tick plus the steps' work, and under load the TPDOs
// would miss the firmware's 500 us collection deadline (feedback_missing).
// A late wake-up is caught up in 100 us steps so simulated time never drifts from real time, but
// at most kMaxCatchUp (20 ms) of it: beyond that the process itself was not running, and the
// drives' time jumps over the excess (catch_up.hpp); each such stall is reported on stderr as it
// happens, with its size, and in the summary at exit. Run it under `chrt -f 70` where permitted
// (a 10 kHz loop on a loaded machine otherwise falls behind). SIGINT/SIGTERM end the loop
// cleanly; bad arguments (a bus that cannot be opened, an EDS path that cannot be written) give
// one line on stderr and exit code 2; a bus that goes down or a failed write, exit code 1.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "hal/linux/monotonic_clock.hpp"
#include "hal/linux/text_file.hpp"
#include "hal/open_bus.hpp"
#include "sim/epos/catch_up.hpp"
#include "sim/epos/eds_writer.hpp"
#include "sim/epos/epos4_drive.hpp"
#include "sim/epos/parameter_store.hpp"
#include "sim/epos/simple_motor.hpp"

namespace {

using namespace hip;

constexpr hal::Nanos kStep = 100'000;  // 10 kHz

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }

std::vector<canopen::NodeId> parse_nodes(const std::string& text) {
  std::vector<canopen::NodeId> nodes;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t comma = std::min(text.find(',', pos), text.size());
    const std::string item = text.substr(pos, comma - pos);
    std::size_t used = 0;
    long v = -1;
    try {
      v = std::stol(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (item.empty() || used != item.size() || v < 1 || v > canopen::kMaxNodeId) {
      throw std::invalid_argument(fmt::format("--nodes: '{}' is not a node id 1..127", item));
    }
    if (std::find(nodes.begin(), nodes.end(), v) != nodes.end()) {
      throw std::invalid_argument(fmt::format("--nodes: node {} given twice", v));
    }
    nodes.push_back(static_cast<canopen::NodeId>(v));
    pos = comma + 1;
  }
  return nodes;
}

double parse_number(const std::string& what, const std::string& text) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (text.empty() || used != text.size() || !std::isfinite(v) || v <= 0.0) {
    throw std::invalid_argument(fmt::format("{}: '{}' is not a positive number", what, text));
  }
  return v;
}

// "2:reversed-motor", "3:encoder-counts=2000", "1:rated-torque=2" onto that node's wiring.
void apply_miswire(const std::string& text,
                   std::map<canopen::NodeId, sim::epos::DriveWiring>& wiring) {
  const std::size_t colon = text.find(':');
  std::vector<canopen::NodeId> node;
  try {
    if (colon != std::string::npos) node = parse_nodes(text.substr(0, colon));
  } catch (const std::invalid_argument&) {
    node.clear();
  }
  if (node.size() != 1) {
    throw std::invalid_argument(
        fmt::format("--miswire '{}': expected NODE:WHAT with a node id 1..127", text));
  }
  const std::string what = text.substr(colon + 1);
  const std::size_t eq = what.find('=');
  const std::string kind = what.substr(0, eq);
  const std::string value = eq == std::string::npos ? "" : what.substr(eq + 1);
  sim::epos::DriveWiring& w = wiring[node.front()];
  if (kind == "reversed-motor" && eq == std::string::npos) {
    w.motor_reversed = true;
  } else if (kind == "reversed-encoder" && eq == std::string::npos) {
    w.encoder_reversed = true;
  } else if (kind == "encoder-counts" && eq != std::string::npos) {
    const double n = parse_number("--miswire encoder-counts", value);
    if (n != std::floor(n) || n < 4 || n > 4.0 * 0x1FFFFFFF) {
      throw std::invalid_argument(
          fmt::format("--miswire encoder-counts: '{}' is not a count 4..2^31", value));
    }
    w.encoder_counts_per_turn = static_cast<std::int32_t>(n);
  } else if (kind == "rated-torque" && eq != std::string::npos) {
    w.rated_torque_factor = parse_number("--miswire rated-torque", value);
  } else {
    throw std::invalid_argument(
        fmt::format("--miswire '{}': WHAT is reversed-motor, reversed-encoder, encoder-counts=N or "
                    "rated-torque=F",
                    text));
  }
}

struct Station {
  std::unique_ptr<hal::CanBus> bus;
  std::unique_ptr<sim::epos::BusSink> sink;
  std::unique_ptr<sim::epos::Epos4Drive> drive;
  sim::epos::SimpleMotor motor;
};

int run(const std::string& bus_spec, const std::vector<canopen::NodeId>& nodes,
        const std::map<canopen::NodeId, sim::epos::DriveWiring>& wiring,
        sim::epos::ParameterStore& store) {
  std::vector<Station> stations;
  stations.reserve(nodes.size());
  for (canopen::NodeId n : nodes) {
    hal::OpenBusResult opened = hal::open_bus(bus_spec);
    if (!opened) {  // a bus string that names no bus is bad input
      std::fprintf(stderr, "epos-sim: --bus: %s\n", opened.error.c_str());
      return 2;
    }
    Station s;
    s.bus = std::move(opened.bus);
    s.sink = std::make_unique<sim::epos::BusSink>(*s.bus);
    sim::epos::DriveConfig cfg;
    if (const auto w = wiring.find(n); w != wiring.end()) cfg.wiring = w->second;
    s.drive = std::make_unique<sim::epos::Epos4Drive>(n, *s.sink, cfg);
    s.drive->use_store(store);
    stations.push_back(std::move(s));
  }

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  const hal::Nanos start = hal::monotonic_clock().now();
  for (Station& s : stations) s.drive->power_on(start);
  std::string list;
  for (canopen::NodeId n : nodes) list += fmt::format("{}{}", list.empty() ? "" : ",", n);
  std::fprintf(stderr, "epos-sim: EPOS4 nodes %s on %s, 10 kHz; Ctrl-C to stop\n", list.c_str(),
               bus_spec.c_str());

  sim::epos::CatchUp clock(start, kStep, sim::epos::kMaxCatchUp);  // the drives' time
  std::uint64_t wakeups = 0, late_steps = 0;
  hal::Nanos max_late = 0;
  hal::CanFrame f;
  // Hands everything pending on every endpoint to its drive, at the drives' time (monotonic).
  auto drain = [&](hal::Nanos t) -> bool {
    for (Station& s : stations) {
      for (;;) {
        const hal::RecvResult r = s.bus->receive(f, 0);  // a deadline in the past polls
        if (r.status == hal::RecvStatus::kFrame) {
          s.drive->on_frame(f, t);
        } else if (r.status == hal::RecvStatus::kError) {
          continue;
        } else if (r.status == hal::RecvStatus::kTimeout) {
          break;
        } else {
          return false;
        }
      }
    }
    return true;
  };
  hal::CanBus& watch = *stations.front().bus;
  while (!g_stop.load()) {
    // Wait for a frame or the next step, whichever comes first.
    const hal::Nanos next = clock.sim_now() + kStep;
    const hal::RecvResult r = watch.receive(f, next);
    ++wakeups;
    const hal::Nanos now = hal::monotonic_clock().now();
    if (const hal::Nanos drop = clock.drop_stall(now)) {
      std::fprintf(
          stderr,
          "epos-sim: stalled: woke %.1f ms late at %.3f s; the drives run the last %.1f ms "
          "and drop %.1f ms (the motors stand still over it)\n",
          static_cast<double>(now - next) * 1e-6, static_cast<double>(now - start) * 1e-9,
          static_cast<double>(sim::epos::kMaxCatchUp) * 1e-6, static_cast<double>(drop) * 1e-6);
    }
    const hal::Nanos sim_now = clock.sim_now();
    if (r.status == hal::RecvStatus::kFrame) {
      stations.front().drive->on_frame(f, sim_now);
    } else if (r.status == hal::RecvStatus::kDown || r.status == hal::RecvStatus::kIoError) {
      std::fprintf(stderr, "epos-sim: bus %s went down\n", bus_spec.c_str());
      return 1;
    }
    if (!drain(sim_now)) {
      std::fprintf(stderr, "epos-sim: bus %s went down\n", bus_spec.c_str());
      return 1;
    }
    if (now < next) continue;
    // Steps due: caught up in 100 us steps (at most kMaxCatchUp's worth, above), so the motors
    // and the drives' loops keep their resolution and stay on real time.
    max_late = std::max(max_late, now - next);
    if (now - next >= kStep) ++late_steps;
    clock.run(now, [&](hal::Nanos t, hal::Nanos dt) {
      for (Station& s : stations) {
        s.motor.set_counts_per_turn(s.drive->encoder_counts_per_turn());
        const sim::MotorCommand cmd = s.drive->step(t, dt, s.motor.feedback());
        s.motor.advance(cmd, static_cast<double>(dt) * 1e-9);
      }
    });
  }
  const sim::epos::StallStats& st = clock.stats();
  std::fprintf(
      stderr,
      "epos-sim: stopped after %.3f s, %.3f s of it simulated; %llu wake-ups, %llu steps started a "
      "step or more "
      "late (caught up), max late %.1f us; %llu stalls beyond the %.0f ms catch-up: %.1f ms "
      "dropped, longest %.1f ms\n",
      static_cast<double>(clock.sim_now() - start) * 1e-9,
      static_cast<double>(clock.sim_now() - start - st.dropped) * 1e-9,
      static_cast<unsigned long long>(wakeups), static_cast<unsigned long long>(late_steps),
      static_cast<double>(max_late) * 1e-3, static_cast<unsigned long long>(st.stalls),
      static_cast<double>(sim::epos::kMaxCatchUp) * 1e-6, static_cast<double>(st.dropped) * 1e-6,
      static_cast<double>(st.longest) * 1e-6);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"epos-sim: emulated maxon EPOS4 drives (CiA 301/402) on a CAN bus"};
  std::string bus;
  std::string nodes_text = "1,2,3";
  std::string eds_file;
  std::string store_file;
  std::string fitted_motor;
  std::vector<std::string> miswires;
  app.add_option("--bus", bus, "bus string: socketcan:IF, udp[:GROUP:PORT] or virtual:NAME");
  app.add_option("--nodes", nodes_text, "comma-separated node ids (1..127)");
  app.add_option("--write-eds", eds_file, "write the emulator's EDS (CiA 306) to FILE and exit");
  app.add_option("--store", store_file,
                 "the drives' non-volatile memory (1010 save / 1011 load) in FILE");
  app.add_option("--fitted-motor", fitted_motor,
                 "dc: brushed DC motors are fitted (6402 must be 1)");
  app.add_option(
      "--miswire", miswires,
      "NODE:WHAT, WHAT = reversed-motor, reversed-encoder, encoder-counts=N, rated-torque=F");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "epos-sim: %s\n", e.what());
    return 2;
  }
  try {
    if (!eds_file.empty()) {
      if (const std::string why = hal::check_output_path(eds_file, "CiA 306 EDS file");
          !why.empty()) {
        std::fprintf(stderr, "epos-sim: --write-eds: %s\n", why.c_str());
        return 2;
      }
      std::ofstream out(eds_file);
      out << sim::epos::write_eds();
      out.close();
      if (!out) {
        std::fprintf(stderr, "epos-sim: cannot write EDS file '%s'\n", eds_file.c_str());
        return 1;
      }
      return 0;
    }
    if (bus.empty()) {
      std::fprintf(stderr, "epos-sim: --bus is required (socketcan:IF, udp or virtual:NAME)\n");
      return 2;
    }
    const std::vector<canopen::NodeId> nodes = parse_nodes(nodes_text);
    std::map<canopen::NodeId, sim::epos::DriveWiring> wiring;
    for (const std::string& m : miswires) apply_miswire(m, wiring);
    for (const auto& [n, w] : wiring) {
      if (std::find(nodes.begin(), nodes.end(), n) == nodes.end()) {
        throw std::invalid_argument(fmt::format("--miswire: node {} is not in --nodes", n));
      }
    }
    if (!fitted_motor.empty()) {
      if (fitted_motor != "dc")
        throw std::invalid_argument(fmt::format("--fitted-motor '{}': expected dc", fitted_motor));
      for (canopen::NodeId n : nodes) wiring[n].motor_type = canopen::kMotorTypeBrushedDc;
    }
    sim::epos::ParameterStore store(store_file);
    if (const std::string problem = store.load(); !problem.empty()) {
      std::fprintf(stderr, "epos-sim: %s\n", problem.c_str());
      return 2;
    }
    return run(bus, nodes, wiring, store);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "epos-sim: %s\n", e.what());
    return 2;
  }
}
