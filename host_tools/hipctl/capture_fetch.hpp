// host_tools/hipctl/capture_fetch.hpp: fetching what the controller's full-rate capture recorded
// (firmware/app/capture_service.hpp), for `hipctl capture` and `hipctl step`
// (capture_command.cpp has the transfer: a sample with a lost frame is fetched again from there).
#pragma once

#include <cstddef>
#include <vector>

#include "firmware/app/capture_service.hpp"
#include "host_tools/hipctl/host_client.hpp"

namespace hip::tools {

struct CaptureFetch {
  std::vector<app::CaptureSample> samples;
  std::size_t frames = 0;  // CaptureData frames received
  int rounds = 0;          // fetches it took
};

// The first `n` recorded samples, every part of each; Failure naming the first incomplete sample
// when some are still missing after the last fetch.
CaptureFetch fetch_capture(HostClient& c, std::size_t n);

}  // namespace hip::tools
