// sim/runner/lockstep_log_streams.hpp: the logs of a lockstep run (telemetry CSV, candump bus log)
// streamed to disk while the run makes them (hal/linux/line_log.hpp), so that a lockstep run that
// is killed or crashes leaves them complete up to its last flush: at most kFlushIntervalNs of
// virtual time is lost (flushes run on the runner's virtual clock, and either log's new line
// flushes both, so a quiet one is not left behind). The files hold exactly what
// TelemetryLog::write_csv and write_lines(bus_log()) would write at the end: byte for byte the
// same log. The files are created by open(), before the run.
#pragma once

#include <string>

#include "hal/linux/line_log.hpp"
#include "sim/runner/lockstep_runner.hpp"

namespace hip::sim::runner {

class LockstepLogStreams {
 public:
  // Creates `csv_path` (its header line written at once) and, unless empty, `bus_path`; the error
  // names the file; empty on success.
  std::string open(const std::string& csv_path, const std::string& bus_path);
  // Sets the runner options' sinks to these logs (the object must outlive the runner's run).
  void attach(LockstepOptions& o);
  // Flushes and closes both; the first write error of either, empty when every write succeeded.
  std::string close();

 private:
  void flush_due(hal::Nanos now);
  hal::LineLog csv_, bus_;
};

}  // namespace hip::sim::runner
