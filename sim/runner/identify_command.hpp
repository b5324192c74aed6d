// sim/runner/identify_command.hpp: `hip-sim --lockstep --identify --plant-perturbation SEED
// [--json] [--out DIR] [--plots]`: run_identify (identify_run.hpp) and its figures, as one JSON
// object or a table; with --out the identified TOML, the fit report, the excitation table and
// the measured against predicted torques of both runs (CSV, and PNG with --plots).
#pragma once

#include <cstdint>
#include <string>

#include "firmware/model/parameters.hpp"

namespace hip::sim::runner {

// Exit status: 0, or 1 when a run stalls, faults or the fit is not physically consistent.
int identify_command(const model::Parameters<double>& nominal, std::uint64_t perturbation_seed,
                     std::uint64_t seed, const std::string& out, bool plots, bool json);

}  // namespace hip::sim::runner
