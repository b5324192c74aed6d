// host_tools/hipctl/capture_client.cpp: see capture_client.hpp.
#include "host_tools/hipctl/capture_client.hpp"

#include <fmt/core.h>

#include <chrono>

#include "firmware/port/linux/cli_checks.hpp"
#include "hal/linux/monotonic_clock.hpp"
#include "host_tools/hipctl/cli_error.hpp"

namespace hip::tools {
namespace {

namespace host = app::host;

constexpr int kFetchRounds = 5;
// A fetch that sends nothing for this long has ended (or stalled: the next round asks again).
constexpr double kStreamSilenceS = 0.3;
// wait_captured asks every kCountPollS; a count that has not grown for kCountQuietPolls asks
// (0.2 s: 200 cycles of a running controller) has stopped: the record ended short.
constexpr double kCountPollS = 0.02;
constexpr int kCountQuietPolls = 10;

std::int16_t s16(const hal::CanFrame& f, std::size_t at) {
  return static_cast<std::int16_t>(std::uint16_t{f.data[at]} | std::uint16_t{f.data[at + 1]} << 8);
}

void take(CaptureRecord& r, const hal::CanFrame& f) {
  const std::size_t slot = std::size_t{f.data[0]} | std::size_t{f.data[1]} << 8;
  const std::size_t i = slot / 8, part = slot % 8;
  if (i >= r.samples.size() || part >= host::kCaptureParts) return;
  app::CaptureSample& s = r.samples[i];
  if (part != 5) {
    const std::size_t first = part < 5 ? 3 * part : 15;
    for (std::size_t k = 0; k < 3; ++k) s.values[first + k] = s16(f, 2 + 2 * k);
  } else {
    s.t_us = static_cast<std::uint32_t>(static_cast<std::uint16_t>(s16(f, 2))) |
             static_cast<std::uint32_t>(static_cast<std::uint16_t>(s16(f, 4))) << 16;
    const auto w = static_cast<std::uint16_t>(s16(f, 6));
    s.mode = static_cast<std::uint8_t>(w);
    s.flags = static_cast<std::uint8_t>(w >> 8);
  }
  r.parts[i] |= static_cast<std::uint8_t>(1u << part);
  ++r.frames;
}

std::size_t first_incomplete(const CaptureRecord& r, std::uint8_t mask) {
  for (std::size_t i = 0; i < r.parts.size(); ++i)
    if ((r.parts[i] & mask) != mask) return i;
  return r.parts.size();
}

// One fetch from sample `from`: receives until every sample from there is complete or the stream
// goes quiet.
void fetch_round(HostClient& c, CaptureRecord& r, std::size_t from, std::uint8_t mask) {
  const HostReplyInfo rep = c.request(
      app::capture_control_frame(host::CaptureOp::kFetch, 0, static_cast<std::uint16_t>(from)),
      "capture fetch");
  if (!rep.accepted())
    throw Failure(fmt::format("capture fetch from sample {}: {}", from, rep.text()));
  const hal::Clock& clock = hal::monotonic_clock();
  hal::Nanos quiet_end = clock.now() + static_cast<hal::Nanos>(kStreamSilenceS * 1e9);
  while (first_incomplete(r, mask) < r.samples.size()) {
    hal::CanFrame f;
    const hal::RecvResult rr = c.bus().receive(f, quiet_end);
    if (rr.status == hal::RecvStatus::kDown || rr.status == hal::RecvStatus::kIoError)
      throw Failure(fmt::format("bus '{}': receive failed", c.spec()));
    if (rr.status != hal::RecvStatus::kFrame) {
      if (clock.now() >= quiet_end) break;
      continue;
    }
    if (f.id != host::id::kCaptureData || f.len != 8 || f.extended) continue;
    take(r, f);
    quiet_end = clock.now() + static_cast<hal::Nanos>(kStreamSilenceS * 1e9);
  }
  (void)c.request(app::capture_control_frame(host::CaptureOp::kStop, 0, 0), "capture stop");
}

}  // namespace

std::uint32_t arm_capture(HostClient& c, std::size_t cycles, double for_s) {
  const auto n = static_cast<std::uint16_t>(std::min<std::size_t>(cycles, 65535));
  const HostReplyInfo arm =
      c.request(app::capture_control_frame(host::CaptureOp::kArm, 0, n), "capture arm");
  const std::uint32_t capacity = arm.detail >> 16;
  if (arm.result == host::RefusalReason::kOutOfRange || cycles > 65535)
    throw BadInput(fmt::format(
        "capture: --for {} s is {} cycles, more than the controller's capacity of {} cycles",
        port::shortest(for_s), cycles, capacity));
  if (!arm.accepted()) throw Failure(fmt::format("capture arm: {}", arm.text()));
  return capacity;
}

std::size_t captured_samples(HostClient& c) {
  const HostReplyInfo r =
      c.request(app::capture_control_frame(host::CaptureOp::kStop, 0, 0), "capture status");
  return r.detail & 0xFFFFu;
}

std::size_t wait_captured(HostClient& c, std::size_t cycles) {
  std::size_t n = captured_samples(c);
  for (int quiet = 0; n < cycles && quiet < kCountQuietPolls;) {
    c.watch(kCountPollS, nullptr);
    const std::size_t m = captured_samples(c);
    quiet = m > n ? 0 : quiet + 1;
    n = m;
  }
  return n;
}

CaptureRecord fetch_capture(HostClient& c, std::size_t n, std::uint8_t mask) {
  CaptureRecord r;
  r.samples.resize(n);
  r.parts.assign(n, 0);
  if (mask != kAllCaptureParts) {
    const HostReplyInfo m = c.request(
        app::capture_control_frame(host::CaptureOp::kFetchParts, 0, mask), "capture fetch parts");
    if (!m.accepted()) throw Failure(fmt::format("capture fetch parts: {}", m.text()));
  }
  for (; r.rounds < kFetchRounds && first_incomplete(r, mask) < n; ++r.rounds)
    fetch_round(c, r, first_incomplete(r, mask), mask);
  std::size_t missing = 0;
  for (std::uint8_t p : r.parts) missing += (p & mask) != mask;
  if (missing > 0)
    throw Failure(
        fmt::format("capture: {} of {} samples incomplete after {} fetches (first: sample {})",
                    missing, n, r.rounds, first_incomplete(r, mask)));
  return r;
}

void set_torque_probe(HostClient& c, int drive, double timeout_s) {
  const auto t0 = std::chrono::steady_clock::now();
  for (;;) {
    const HostReplyInfo r = c.request(app::capture_control_frame(host::CaptureOp::kTorqueProbe, 0,
                                                                 static_cast<std::uint16_t>(drive)),
                                      "torque probe");
    if (r.result == host::RefusalReason::kWrongMode)
      throw Failure(fmt::format(
          "torque probe on drive {}: refused: the drives must be disabled for the remap", drive));
    if (!r.accepted()) throw Failure(fmt::format("torque probe on drive {}: {}", drive, r.text()));
    if ((r.detail >> 16) == 0 && (r.detail & 0xFFu) == static_cast<unsigned>(drive)) return;
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > timeout_s)
      throw Failure(fmt::format("torque probe on drive {}: remap not done after {} s", drive,
                                port::shortest(timeout_s)));
    c.watch(0.02, nullptr);
  }
}

}  // namespace hip::tools
