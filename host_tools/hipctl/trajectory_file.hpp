// host_tools/hipctl/trajectory_file.hpp: reads a q-space trajectory file (rows t, alpha, beta,
// gamma in s and rad; commas or whitespace; '#' comments; an optional header line) for the host
// tools, with errors that name the file, line and column. Sampling uses the controller's own
// spline (firmware/control/trajectory_table.hpp), so hipctl computes exactly what the firmware
// will play.
#pragma once

#include <memory>
#include <string>

#include "firmware/control/trajectory_table.hpp"

namespace hip::tools {

inline constexpr std::size_t kMaxFileRows = 100000;

class QTrajectoryFile {
 public:
  using Table = control::TableTrajectory<double, kMaxFileRows>;
  explicit QTrajectoryFile(std::unique_ptr<Table> table) : table_(std::move(table)) {}
  double t_begin() const { return 0.0; }
  double t_end() const { return table_->duration(); }
  std::size_t rows() const { return table_->size(); }
  control::TrajectorySample<double> sample(double t) const { return table_->sample(t); }

 private:
  std::unique_ptr<Table> table_;
};

// Throws BadInput: "FILE:LINE:COL: <problem>" (a non-number, a wrong field count, time not
// increasing, a non-finite value, too few or too many rows) or "FILE: cannot open".
QTrajectoryFile read_trajectory_file(const std::string& path);

}  // namespace hip::tools
