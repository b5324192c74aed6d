// sim/runner/plant_mechanism.cpp: see plant_mechanism.hpp.
#include "sim/runner/plant_mechanism.hpp"

#include <fmt/format.h>
#include <time.h>

#include "sim/runner/sync_exchange.hpp"

namespace hip::sim::runner {

namespace {
double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
}  // namespace

void PlantMechanism::advance(hal::Nanos now, hal::Nanos dt,
                             const std::array<MotorCommand, 3>& commands, const DriveSet& drives) {
  for (std::size_t i = 0; i < 3; ++i)
    plant_.set_brake_output(static_cast<int>(i),
                            drives[i] == nullptr || drives[i]->brake_engaged());
  if (!released_) {
    bool all = true;
    for (const epos::Epos4Drive* d : drives)
      all = all && d != nullptr && d->state() == canopen::cia402::State::kOperationEnabled;
    released_ = all;
    if (!released_) return;  // still on the home lock: the mechanism does not move
  }
  try {
    if (measure_cpu_) {
      const double c0 = thread_cpu_s();
      plant_.step(static_cast<double>(dt) * 1e-9, commands);
      cpu_s_ += thread_cpu_s() - c0;
    } else {
      plant_.step(static_cast<double>(dt) * 1e-9, commands);
    }
  } catch (const std::exception& e) {
    throw LockstepStall(fmt::format("lockstep watchdog: the plant did not step at t = {:.4f} s: {}",
                                    static_cast<double>(now) * 1e-9, e.what()));
  }
}

void PlantMechanism::sync_arrived(const DriveSet& drives) {
  runner::sync_arrived(plant_, released_, drives, SyncLatch::kIntervalEnd);
  if (!synced_) {
    q_sync_ = plant_.q();
    theta_sync_ = plant_.theta();
    synced_ = true;
  }
}

void PlantMechanism::sync_answered() {
  runner::sync_answered(plant_, released_, SyncLatch::kIntervalEnd);
}

}  // namespace hip::sim::runner
