// sim/runner/sync_exchange.hpp: a SYNC's arrival as an exchange instant of its own between the
// emulated drives and the plant, for both runners (lockstep_harness.hpp via plant_mechanism.hpp,
// and realtime_sim.hpp). At the SYNC the drives sense the motors and latch (their synchronous
// TPDOs carry what was latched) and the plant ends its mechanics interval
// (Plant::close_interval): the drives change torque only at SYNCs, so each interval carries one
// torque demand, and the pose paired with a cycle is the one the drives measured.
// Where the interval ends differs by what time costs:
//   kIntervalEnd (lockstep): virtual time stands still, so the interval ends first and the drives
//     latch the integrated angles at its end.
//   kPrediction (real time): the integration takes tens of microseconds of wall time that the
//     TPDOs would wait for, so the drives latch the plant's prediction inside the interval
//     (plant.hpp: within one encoder count), answer, and the interval ends after.
// An unreleased plant (still on its home lock) has no interval to end.
#pragma once

#include "sim/plant/plant.hpp"
#include "sim/runner/lockstep_harness.hpp"

namespace hip::sim::runner {

enum class SyncLatch { kIntervalEnd, kPrediction };

// Before any drive is handed the SYNC: the drives present (non-null) sense the plant.
void sync_arrived(Plant& plant, bool released, const DriveSet& drives, SyncLatch latch);
// After every drive has had it (their TPDOs are out).
void sync_answered(Plant& plant, bool released, SyncLatch latch);

}  // namespace hip::sim::runner
