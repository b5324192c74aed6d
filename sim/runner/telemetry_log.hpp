// sim/runner/telemetry_log.hpp: the runners' telemetry, one row per control cycle, written as
// CSV for host_tools/plot/plot_csv.py and for people. Columns (SI units, link side unless said):
//   t (s), mode, phase,
//   qd1..3 desired platform angles (rad), q1..3 the plant's true pose (rad),
//   qe1..3 the controller's estimate (rad), theta1..3 true link angles (rad),
//   thetad1..3 desired link angles (rad), tau1..3 commanded motor-shaft torque (N m),
//   tauff1..3 its feedforward part (N m), taum1..3 the motor torque the plant produced (N m, k_t
//   i), i1..3 winding currents (A), sw1..3 drive statuswords, err_deg the orientation error angle
//   between R(qd) and R(q) (degrees).
// Numbers are printed with 17 significant digits so a log is an exact record (determinism tests
// compare bytes).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "firmware/model/orientation_error.hpp"

namespace hip::sim::runner {

struct TelemetryRow {
  double t = 0;
  int mode = 0;
  int phase = 0;
  std::array<double, 3> qd{}, q{}, qe{}, theta{}, thetad{}, tau{}, tauff{}, taum{}, current{};
  std::array<std::uint16_t, 3> statusword{};
  double err_deg = 0;
};

using model::orientation_error;  // rad, between two poses (firmware/model/orientation_error.hpp)

// The CSV's header line and one row (each without the newline), as csv() writes them: for a log
// streamed to disk row by row (realtime_sim.cpp).
const char* telemetry_csv_header();
void append_csv_row(std::string& line, const TelemetryRow& r);

class TelemetryLog {
 public:
  void add(const TelemetryRow& r) { rows_.push_back(r); }
  const std::vector<TelemetryRow>& rows() const { return rows_; }
  std::string csv() const;
  // Throws std::runtime_error naming the path when it cannot be written.
  void write_csv(const std::string& path) const;

 private:
  std::vector<TelemetryRow> rows_;
};

// Writes lines (each without its newline) to `path`; throws naming the path on failure.
void write_lines(const std::string& path, const std::vector<std::string>& lines);

}  // namespace hip::sim::runner
