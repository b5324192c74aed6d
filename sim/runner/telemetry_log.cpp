// sim/runner/telemetry_log.cpp: see telemetry_log.hpp.
#include "sim/runner/telemetry_log.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>

#include "firmware/model/rotation.hpp"

namespace hip::sim::runner {

const char* telemetry_csv_header() {
  return "t,mode,phase,qd1,qd2,qd3,q1,q2,q3,qe1,qe2,qe3,theta1,theta2,theta3,thetad1,thetad2,"
         "thetad3,"
         "tau1,tau2,tau3,tauff1,tauff2,tauff3,taum1,taum2,taum3,i1,i2,i3,sw1,sw2,sw3,err_deg";
}

void append_csv_row(std::string& line, const TelemetryRow& r) {
  auto out = std::back_inserter(line);
  fmt::format_to(out, "{:.17g},{},{}", r.t, r.mode, r.phase);
  for (const auto* a :
       {&r.qd, &r.q, &r.qe, &r.theta, &r.thetad, &r.tau, &r.tauff, &r.taum, &r.current})
    for (double v : *a) fmt::format_to(out, ",{:.17g}", v);
  for (auto v : r.statusword) fmt::format_to(out, ",{}", v);
  fmt::format_to(out, ",{:.17g}", r.err_deg);
}

std::string TelemetryLog::csv() const {
  std::string s = telemetry_csv_header();
  s += '\n';
  s.reserve(rows_.size() * 600 + s.size());
  for (const TelemetryRow& r : rows_) {
    append_csv_row(s, r);
    s += '\n';
  }
  return s;
}

void TelemetryLog::write_csv(const std::string& path) const {
  std::ofstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(fmt::format("cannot write {}", path));
  f << csv();
  if (!f) throw std::runtime_error(fmt::format("cannot write {}", path));
}

void write_lines(const std::string& path, const std::vector<std::string>& lines) {
  std::ofstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(fmt::format("cannot write {}", path));
  for (const auto& l : lines) f << l << '\n';
  if (!f) throw std::runtime_error(fmt::format("cannot write {}", path));
}

}  // namespace hip::sim::runner
