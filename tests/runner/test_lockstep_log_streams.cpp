// tests/runner/test_lockstep_log_streams.cpp: a lockstep run's logs streamed to disk
// (sim/runner/lockstep_log_streams.hpp). While the run goes on, the files on disk are what a kill
// would leave (a SIGKILL loses only what is still in the process's memory): at every check they
// end on a whole line and hold every row up to the flush interval (50 ms of virtual time) plus
// one period before the runner's clock. At the end they are byte for byte the logs the runner
// keeps in memory (TelemetryLog::csv, bus_log), which hip-sim used to write at the end.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "firmware/control/default_config.hpp"
#include "firmware/model/default_parameters.hpp"
#include "hal/linux/line_log.hpp"
#include "sim/runner/lockstep_log_streams.hpp"
#include "sim/runner/lockstep_runner.hpp"

namespace hip::sim::runner {
namespace {

std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// The last whole line of `text` (without its newline); empty when there is none.
std::string last_line(const std::string& text) {
  if (text.size() < 2) return {};
  const std::size_t end = text.size() - 1;
  const std::size_t start = text.rfind('\n', end - 1);
  return text.substr(start == std::string::npos ? 0 : start + 1,
                     end - (start == std::string::npos ? 0 : start + 1));
}

TEST(RunnerLockstepLogStreams, OnDiskUpToTheFlushIntervalAndByteIdenticalAtTheEnd) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("hip_log_streams_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string csv = (dir / "run.csv").string(), bus = (dir / "run_bus.log").string();
  LockstepOptions o;
  o.plant_parameters = model::default_parameters<double>();
  o.controller = control::default_controller_config<double>(o.plant_parameters);
  LockstepLogStreams logs;
  ASSERT_EQ(logs.open(csv, bus), "");
  logs.attach(o);
  {
    LockstepRunner r(o);
    r.bring_up();
    r.host().command(control::CommandType::kMoveTo, Eigen::Vector3d(0.1, -0.05, 0.05));
    const double bound_s = static_cast<double>(hal::LineLog::kFlushIntervalNs + o.period) * 1e-9;
    double worst_csv_s = 0, worst_bus_s = 0;
    for (int k = 0; k < 20; ++k) {
      r.run(37);  // not a multiple of the flush interval
      const double now_s = static_cast<double>(r.now()) * 1e-9;
      const std::string c = slurp(csv), b = slurp(bus);
      ASSERT_FALSE(c.empty());
      ASSERT_EQ(c.back(), '\n') << "the CSV on disk ends inside a line";
      ASSERT_FALSE(b.empty());
      ASSERT_EQ(b.back(), '\n') << "the bus log on disk ends inside a line";
      // CSV: t is the first field; candump: "(SECONDS.MICROS) vcan0 ...", stamped from
      // kBusLogEpoch.
      const double t_csv = std::stod(last_line(c));
      const double t_bus = std::stod(last_line(b).substr(1)) -
                           static_cast<double>(LockstepRunner::kBusLogEpoch) * 1e-9;
      worst_csv_s = std::max(worst_csv_s, now_s - t_csv);
      worst_bus_s = std::max(worst_bus_s, now_s - t_bus);
    }
    std::printf(
        "[log-streams] on disk behind the virtual clock by at most %.4f s (CSV), %.4f s (bus log); "
        "bound %.4f s\n",
        worst_csv_s, worst_bus_s, bound_s);
    EXPECT_LE(worst_csv_s, bound_s);
    EXPECT_LE(worst_bus_s, bound_s);
    ASSERT_EQ(logs.close(), "");
    EXPECT_EQ(slurp(csv), r.telemetry().csv());
    std::string mem;
    for (const auto& s : r.bus_log()) mem += s + "\n";
    EXPECT_EQ(slurp(bus), mem);
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace hip::sim::runner
