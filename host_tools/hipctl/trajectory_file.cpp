// host_tools/hipctl/trajectory_file.cpp: see trajectory_file.hpp.
#include "host_tools/hipctl/trajectory_file.hpp"

#include <fmt/core.h>

#include <charconv>
#include <cmath>
#include <sstream>

#include "hal/linux/text_file.hpp"
#include "host_tools/hipctl/cli_error.hpp"

namespace hip::tools {
namespace {

constexpr const char* kColumns[4] = {"t", "alpha", "beta", "gamma"};

bool is_separator(char c) { return c == ' ' || c == '\t' || c == ',' || c == '\r'; }

}  // namespace

QTrajectoryFile read_trajectory_file(const std::string& path) {
  const hal::TextFileResult file = hal::read_text_file(path, "trajectory file");
  if (!file) throw BadInput(file.error);
  std::istringstream in(file.text);
  auto table = std::make_unique<QTrajectoryFile::Table>();
  table->begin();
  std::string line;
  std::size_t line_no = 0, rows = 0;
  double last_t = -INFINITY;
  std::vector<QTrajectoryFile::Row> raw;
  while (std::getline(in, line)) {
    ++line_no;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    double v[4] = {};
    std::array<std::size_t, 4> col{};
    int field = 0;
    std::size_t i = 0;
    bool header = false;
    while (i < line.size()) {
      while (i < line.size() && is_separator(line[i])) ++i;
      if (i >= line.size()) break;
      std::size_t j = i;
      while (j < line.size() && !is_separator(line[j])) ++j;
      const std::string_view text(line.data() + i, j - i);
      if (field >= 4) {
        throw BadInput(fmt::format("{}:{}:{}: more than 4 fields (t, alpha, beta, gamma)", path,
                                   line_no, i + 1));
      }
      double x = 0;
      const char* first = text.data() + (text.front() == '+' ? 1 : 0);
      const auto r = std::from_chars(first, text.data() + text.size(), x);
      if (r.ec != std::errc() || r.ptr != text.data() + text.size()) {
        if (rows == 0 && !header && line_no == 1 && field == 0) {
          header = true;  // a header line such as "t,alpha,beta,gamma"
          break;
        }
        throw BadInput(fmt::format("{}:{}:{}: {} '{}' is not a number", path, line_no, i + 1,
                                   kColumns[field], text));
      }
      if (!std::isfinite(x)) {
        throw BadInput(
            fmt::format("{}:{}:{}: {} is not finite", path, line_no, i + 1, kColumns[field]));
      }
      col[static_cast<std::size_t>(field)] = i + 1;
      v[field++] = x;
      i = j;
    }
    if (header || field == 0) continue;
    if (field != 4) {
      throw BadInput(fmt::format("{}:{}:{}: {} fields, expected 4 (t, alpha, beta, gamma)", path,
                                 line_no, line.size() + 1, field));
    }
    if (rows > 0 && v[0] - raw.front().t > kMaxFileTime) {
      throw BadInput(fmt::format(
          "{}:{}:{}: time {:g} s is {:g} s after the first row; a table spans at most {} s "
          "(what a table row carries to the controller)",
          path, line_no, col[0], v[0], v[0] - raw.front().t, kMaxFileTime));
    }
    if (!(v[0] > last_t)) {
      throw BadInput(fmt::format("{}:{}:1: time {:g} s does not increase (previous row {:g} s)",
                                 path, line_no, v[0], last_t));
    }
    if (rows == kMaxFileRows) {
      throw BadInput(fmt::format("{}:{}: more than {} rows", path, line_no, kMaxFileRows));
    }
    last_t = v[0];
    table->push(v[0], model::Vec3<double>(v[1], v[2], v[3]));
    raw.push_back({v[0], model::Vec3<double>(v[1], v[2], v[3]), line_no, col});
    ++rows;
  }
  if (rows < 2) throw BadInput(fmt::format("{}: {} data rows, need at least 2", path, rows));
  const auto result = table->finish();
  if (result.status != control::TableStatus::kOk) {
    throw BadInput(fmt::format("{}: row {}: {}", path, result.line,
                               control::table_status_name(result.status)));
  }
  return QTrajectoryFile(std::move(table), std::move(raw));
}

}  // namespace hip::tools
