// sim/runner/lockstep_log_streams.cpp: see lockstep_log_streams.hpp.
#include "sim/runner/lockstep_log_streams.hpp"

namespace hip::sim::runner {

std::string LockstepLogStreams::open(const std::string& csv_path, const std::string& bus_path) {
  if (std::string e = csv_.open(csv_path, "telemetry CSV"); !e.empty()) return e;
  csv_.line(telemetry_csv_header(), 0);
  csv_.flush();
  if (!bus_path.empty()) {
    if (std::string e = bus_.open(bus_path, "bus log"); !e.empty()) return e;
  }
  return {};
}

void LockstepLogStreams::flush_due(hal::Nanos now) {
  csv_.flush_if_due(now);
  if (bus_.is_open()) bus_.flush_if_due(now);
}

void LockstepLogStreams::attach(LockstepOptions& o) {
  o.on_telemetry_row = [this](const TelemetryRow& r, hal::Nanos now) {
    append_csv_row(csv_.begin_line(), r);
    csv_.end_line(now);
    flush_due(now);
  };
  if (bus_.is_open()) {
    o.on_bus_line = [this](const std::string& line, hal::Nanos now) {
      bus_.line(line, now);
      flush_due(now);
    };
  }
}

std::string LockstepLogStreams::close() {
  std::string e = csv_.close();
  if (bus_.is_open()) {
    std::string b = bus_.close();
    if (e.empty()) e = b;
  }
  return e;
}

}  // namespace hip::sim::runner
