// host_tools/hipctl/trajectory_file.hpp: reads a q-space trajectory file (rows t, alpha, beta,
// gamma in s and rad; commas or whitespace; '#' comments; an optional header line) for the host
// tools, with errors that name the file, line and column. Sampling uses the controller's own
// spline (firmware/control/trajectory_table.hpp), so hipctl computes exactly what the firmware
// will play.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "firmware/control/trajectory_table.hpp"

namespace hip::tools {

inline constexpr std::size_t kMaxFileRows = 100000;
// The longest table: the last time a HostTableTime row can carry (host_protocol.hpp's `t`: 32 bits
// of 1 us), and a bound that keeps sampling a file finite.
inline constexpr double kMaxFileTime = 4294.967295;

class QTrajectoryFile {
 public:
  using Table = control::TableTrajectory<double, kMaxFileRows>;
  struct Row {
    double t = 0;  // s, as in the file
    model::Vec3<double> q = model::Vec3<double>::Zero();
    std::size_t line = 0;                 // 1-based line in the file
    std::array<std::size_t, 4> column{};  // 1-based column of each field (t, alpha, beta, gamma)
  };
  QTrajectoryFile(std::unique_ptr<Table> table, std::vector<Row> raw)
      : table_(std::move(table)), raw_(std::move(raw)) {}
  const std::vector<Row>& raw() const { return raw_; }
  double t_begin() const { return 0.0; }
  double t_end() const { return table_->duration(); }
  std::size_t rows() const { return table_->size(); }
  control::TrajectorySample<double> sample(double t) const { return table_->sample(t); }

 private:
  std::unique_ptr<Table> table_;
  std::vector<Row> raw_;
};

// Throws BadInput: "FILE:LINE:COL: <problem>" (a non-number, a wrong field count, time not
// increasing, a non-finite value, too few or too many rows) or "FILE: cannot open".
QTrajectoryFile read_trajectory_file(const std::string& path);

}  // namespace hip::tools
