// sim/runner/sync_exchange.cpp: see sync_exchange.hpp.
#include "sim/runner/sync_exchange.hpp"

namespace hip::sim::runner {

void sync_arrived(Plant& plant, bool released, const DriveSet& drives, SyncLatch latch) {
  if (released && latch == SyncLatch::kIntervalEnd) plant.close_interval();
  for (std::size_t i = 0; i < drives.size(); ++i)
    if (drives[i] != nullptr) drives[i]->sense(plant.feedback(static_cast<int>(i)));
}

void sync_answered(Plant& plant, bool released, SyncLatch latch) {
  if (released && latch == SyncLatch::kPrediction) plant.close_interval();
}

}  // namespace hip::sim::runner
