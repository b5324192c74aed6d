// sim/runner/scenarios.hpp: the fault scenarios of `hip-sim --lockstep --scenario NAME`, one row
// of the fault-reaction policy each (firmware/control/fault_codes.hpp): a fault injected into the
// lockstep closed loop (the drives' fault injection, the virtual bus's drop rules, host
// commands), the reaction on the drives and the plant under gravity, and the recovery by host
// commands only (LockstepHost: the frames hipctl sends). Each reports:
//   pose_drift_deg  the largest orientation excursion of the plant's true pose from the pose at
//                   the fault, from the fault until the joint is held again (the end of the run)
//   recovered       the run ends enabled (drives in Operation enabled), holding, no fault latched,
//                   not recovering, and only host commands got it there
//   faults          the names of every fault latched during the run, in order
// The table is a list of rows so that more scenarios are one row each (kScenarios in
// scenarios.cpp).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "firmware/model/parameters.hpp"

namespace hip::sim::runner {

struct ScenarioOptions {
  model::Parameters<double> parameters{};  // plant and controller model (--params)
  std::uint64_t seed = 1;
};

struct ScenarioResult {
  std::string name;  // the row's name (set by the dispatch)
  double pose_drift_deg = 0;
  bool recovered = false;
  std::vector<std::string> faults;
  std::string note;    // one line on what happened (the hold, the brake, the recovery path)
  double fault_s = 0;  // virtual time of the injection (rows that record it)
  double recovered_s =
      0;  // virtual time the controller was enabled again (0: never or not recorded)
};

struct Scenario {
  std::string_view name;
  std::string_view summary;
  ScenarioResult (*run)(const ScenarioOptions&);
};

std::span<const Scenario> scenarios();
const Scenario* find_scenario(std::string_view name);  // nullptr if unknown
std::string scenario_json(const ScenarioResult& r);    // one JSON object (hip-sim --json)

}  // namespace hip::sim::runner
