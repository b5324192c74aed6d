// sim/runner/plant_mechanism.hpp: the Simbody plant (sim/plant) as the lockstep harness's
// mechanism. The drives and the plant exchange current and angle every sub-step; at a SYNC's
// arrival the plant ends its interval and the drives latch there (sync_exchange.hpp,
// kIntervalEnd), and the plant's true state at the period's first SYNC is kept for the period's
// telemetry. Each holding brake follows its drive's brake output (engaged while unpowered).
// With hold_until_enabled the mechanism rests on its home lock until all three drives are in
// operation enabled: without it the unpowered links fall under gravity during boot and SDO
// configuration, and a run would start from wherever they fell.
#pragma once

#include <Eigen/Core>

#include "sim/plant/plant.hpp"
#include "sim/runner/lockstep_harness.hpp"

namespace hip::sim::runner {

class PlantMechanism final : public LockstepMechanism {
 public:
  // measure_cpu: time the plant's step with the thread CPU clock (two system calls per sub-step).
  PlantMechanism(Plant& plant, bool hold_until_enabled, bool measure_cpu)
      : plant_(plant), released_(!hold_until_enabled), measure_cpu_(measure_cpu) {}

  MotorFeedback feedback(std::size_t axis, const epos::Epos4Drive& /*drive*/) override {
    return plant_.feedback(static_cast<int>(axis));
  }
  // Throws LockstepStall when the plant cannot step.
  void advance(hal::Nanos now, hal::Nanos dt, const std::array<MotorCommand, 3>& commands,
               const DriveSet& drives) override;
  void sync_arrived(const DriveSet& drives) override;
  void sync_answered() override;

  bool released() const { return released_; }  // the plant left its home lock
  double cpu_s() const { return cpu_s_; }      // thread CPU time in the plant's step
  // The plant at the first SYNC arrival since forget_sync(); false: none came.
  bool synced() const { return synced_; }
  const Eigen::Vector3d& q_at_sync() const { return q_sync_; }
  const Eigen::Vector3d& theta_at_sync() const { return theta_sync_; }
  void forget_sync() { synced_ = false; }

 private:
  Plant& plant_;
  bool released_;
  bool measure_cpu_;
  double cpu_s_ = 0;
  bool synced_ = false;
  Eigen::Vector3d q_sync_ = Eigen::Vector3d::Zero(), theta_sync_ = Eigen::Vector3d::Zero();
};

}  // namespace hip::sim::runner
