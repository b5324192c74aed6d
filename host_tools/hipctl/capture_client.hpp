// host_tools/hipctl/capture_client.hpp: hipctl's side of the controller's full-rate capture
// (firmware/app/capture_service.hpp): arm, fetch with re-fetch of lost frames, and the torque
// probe (which drive's actual torque the capture's part 6 carries). Used by `hipctl capture` and
// by `hipctl identify` on a rig.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "firmware/app/capture_service.hpp"
#include "host_tools/hipctl/host_client.hpp"

namespace hip::tools {

inline constexpr std::uint8_t kAllCaptureParts = (1u << app::host::kCaptureParts) - 1;

struct CaptureRecord {
  std::vector<app::CaptureSample> samples;
  std::vector<std::uint8_t> parts;  // bit p: part p of the sample arrived
  std::size_t frames = 0;
  int rounds = 0;  // fetches it took
};

// Arms `cycles` cycles from the next one; returns the controller's capacity. BadInput (naming the
// capacity) for more than it holds, Failure for another refusal.
std::uint32_t arm_capture(HostClient& c, std::size_t cycles, double for_s);
// How many samples the controller has recorded.
std::size_t captured_samples(HostClient& c);
// Waits until the controller has recorded `cycles` samples, or its count has stopped growing;
// returns the count. The record fills one sample per cycle the controller runs, and a controller
// process that missed ticks on a loaded host skips them rather than catching up: its record then
// completes later than the wall clock says, so a fixed wait would find it short.
std::size_t wait_captured(HostClient& c, std::size_t cycles);
// Fetches samples 0..n-1, the parts in `mask` (bit p = part p), re-fetching from the first
// incomplete sample up to five times; Failure naming the samples still incomplete then.
CaptureRecord fetch_capture(HostClient& c, std::size_t n, std::uint8_t mask = kAllCaptureParts);
// Makes drive `drive` (1-3; 0: none) the torque probe and waits until its remap is done. Failure
// with the controller's reason if refused (the drives must be disabled) or not done in time.
void set_torque_probe(HostClient& c, int drive, double timeout_s = 2.0);

}  // namespace hip::tools
