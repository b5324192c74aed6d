// sim/runner/fault_scenario.cpp: see fault_scenario.hpp.
#include "sim/runner/fault_scenario.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdio>

#include "sim/runner/paper_run.hpp"
#include "sim/runner/telemetry_log.hpp"

namespace hip::sim::runner {
namespace {
constexpr double kRadToDeg = 57.295779513082320876798154814105;

std::string json_string(std::string_view s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o + "\"";
}
}  // namespace

static void recover_steps(LockstepRunner& r, ScenarioResult& out, int settle_cycles);

ScenarioWatch::ScenarioWatch(LockstepRunner& r) : r_(r) {
  r_.on_cycle = [this](LockstepRunner&) { sample(); };
}

void ScenarioWatch::arm() {
  armed_ = true;
  q_fault_ = r_.plant().q();
  fault_s_ = static_cast<double>(r_.now()) * 1e-9;
}

void ScenarioWatch::sample() {
  const auto& sup = r_.node().controller().supervisor();
  for (std::size_t i = 0; i < sup.count(); ++i) {
    const std::string n(control::fault_name(sup.fault(i).code));
    if (std::find(faults_.begin(), faults_.end(), n) == faults_.end()) faults_.push_back(n);
  }
  if (armed_)
    drift_deg_ = std::max(drift_deg_, orientation_error(q_fault_, r_.plant().q()) * kRadToDeg);
}

void ScenarioWatch::finish(ScenarioResult& out) const {
  out.pose_drift_deg = drift_deg_;
  out.faults = faults_;
  out.fault_s = fault_s_;
}

void recover_by_commands(LockstepRunner& r, ScenarioResult& out, int settle_cycles) {
  try {
    recover_steps(r, out, settle_cycles);
  } catch (const LockstepStall& e) {
    out.recovered = false;
    out.note += fmt::format("{}not recovered: {}", out.note.empty() ? "" : "; ", e.what());
  }
}

static void recover_steps(LockstepRunner& r, ScenarioResult& out, int settle_cycles) {
  using control::Mode;
  auto mode = [&] { return r.node().controller().mode(); };
  if (mode() == Mode::kFault) {
    // The node resets the faulted drives first, then the core (controller_node.hpp).
    r.host().command(control::CommandType::kReset);
    r.run_until([&] { return mode() == Mode::kReady; }, 2000,
                "the controller reaching 'ready' after reset");
  }
  r.host().command(control::CommandType::kEnable);
  r.run_until([&] { return mode() == Mode::kEnabled; }, 2000,
              "the controller reaching 'enabled' after enable");
  out.recovered_s = static_cast<double>(r.now()) * 1e-9;
  r.run(settle_cycles);
  const auto& m = r.node().master();
  out.recovered = mode() == Mode::kEnabled && r.node().controller().supervisor().count() == 0 &&
                  m.all_enabled();
  for (int i = 0; i < 3; ++i)
    out.recovered =
        out.recovered && r.drive(i).state() == canopen::cia402::State::kOperationEnabled;
}

std::string scenario_json(const ScenarioResult& r) {
  std::string faults;
  for (const auto& f : r.faults) faults += (faults.empty() ? "" : ", ") + json_string(f);
  return fmt::format(
      "{{\"scenario\": {}, \"pose_drift_deg\": {:.6g}, \"recovered\": {}, \"faults\": [{}], "
      "\"fault_s\": {:.4f}, \"recovered_s\": {:.4f}, \"note\": {}}}",
      json_string(r.name), r.pose_drift_deg, r.recovered ? "true" : "false", faults, r.fault_s,
      r.recovered_s, json_string(r.note));
}

}  // namespace hip::sim::runner
