// firmware/app/capture_service.cpp: see capture_service.hpp for the capture and its transfer.
#include "firmware/app/capture_service.hpp"

#include <cmath>

#include "firmware/app/host_server.hpp"

namespace hip::app {
namespace {

// A value in the host protocol's scale, rounded and clamped to int16 (as write() does for a field).
std::int16_t to_raw(Real v, Real scale) noexcept {
  const Real steps = std::nearbyint(v / scale);
  if (!(steps >= Real(-32768))) return -32768;  // also NaN
  if (steps > Real(32767)) return 32767;
  return static_cast<std::int16_t>(steps);
}

void put16(hal::CanFrame& f, std::size_t at, std::uint16_t v) noexcept {
  f.data[at] = static_cast<std::uint8_t>(v);
  f.data[at + 1] = static_cast<std::uint8_t>(v >> 8);
}

}  // namespace

hal::CanFrame capture_data_frame(const CaptureSample& s, std::size_t index,
                                 std::size_t part) noexcept {
  hal::CanFrame f = host::make_frame(*host::find_message(host::id::kCaptureData));
  put16(f, 0, static_cast<std::uint16_t>(index * 8 + part));
  if (part < 5) {
    for (std::size_t k = 0; k < 3; ++k)
      put16(f, 2 + 2 * k, static_cast<std::uint16_t>(s.values[3 * part + k]));
  } else {
    put16(f, 2, static_cast<std::uint16_t>(s.t_us));
    put16(f, 4, static_cast<std::uint16_t>(s.t_us >> 16));
    put16(f, 6, static_cast<std::uint16_t>(s.mode | std::uint16_t{s.flags} << 8));
  }
  return f;
}

void CaptureService::decode(const hal::CanFrame& f, HostServer& host) noexcept {
  const auto op = static_cast<host::CaptureOp>(f.data[0]);
  const std::uint8_t seq = f.data[1];
  const std::size_t arg = std::size_t{f.data[2]} | std::size_t{f.data[3]} << 8;
  constexpr std::uint32_t kCap = static_cast<std::uint32_t>(kCaptureCapacity) << 16;
  switch (op) {
    case host::CaptureOp::kArm: {
      const std::size_t n = arg == 0 ? kCaptureCapacity : arg;
      if (n > kCaptureCapacity)
        return host.reply(host::id::kCaptureControl, seq, host::RefusalReason::kOutOfRange, kCap);
      sending_ = false;
      count_ = 0;
      target_ = n;
      return host.reply(host::id::kCaptureControl, seq, host::RefusalReason::kAccepted,
                        static_cast<std::uint32_t>(n) | kCap);
    }
    case host::CaptureOp::kFetch:
      if (arg >= count_ && !(arg == 0 && count_ == 0))
        return host.reply(host::id::kCaptureControl, seq, host::RefusalReason::kOutOfRange,
                          static_cast<std::uint32_t>(count_) | kCap);
      tx_sample_ = arg;
      tx_part_ = 0;
      sending_ = count_ > 0;
      return host.reply(host::id::kCaptureControl, seq, host::RefusalReason::kAccepted,
                        static_cast<std::uint32_t>(count_) | kCap);
    case host::CaptureOp::kStop:
      sending_ = false;
      return host.reply(host::id::kCaptureControl, seq, host::RefusalReason::kAccepted,
                        static_cast<std::uint32_t>(count_) | kCap);
  }
  host.reply(host::id::kCaptureControl, seq, host::RefusalReason::kUnknownCommand, 0);
}

void CaptureService::record(const control::TelemetryRecord<Real>& t,
                            bool deadline_missed) noexcept {
  if (count_ >= target_) return;
  if (count_ == 0) t0_ns_ = t.now_ns;
  CaptureSample& s = samples_[count_++];
  const Real angle = static_cast<Real>(host::kAngleScale),
             rate = static_cast<Real>(host::kRateScale),
             torque = static_cast<Real>(host::kTorqueScale);
  for (std::size_t k = 0; k < 3; ++k) {
    s.values[0 + k] = to_raw(t.theta_desired[k], angle);
    s.values[3 + k] = to_raw(t.theta[k], angle);
    s.values[6 + k] = to_raw(t.thetadot_desired[k], rate);
    s.values[9 + k] = to_raw(t.thetadot[k], rate);
    s.values[12 + k] = to_raw(t.torque[k], torque);
  }
  s.t_us = static_cast<std::uint32_t>((t.now_ns - t0_ns_) / 1000);
  s.mode = static_cast<std::uint8_t>(t.mode);
  s.flags = deadline_missed ? kCaptureDeadlineMiss : 0;
}

bool CaptureService::next_frame(hal::CanFrame& out) noexcept {
  if (!sending_) return false;
  out = capture_data_frame(samples_[tx_sample_], tx_sample_, tx_part_);
  if (++tx_part_ == host::kCaptureParts) {
    tx_part_ = 0;
    if (++tx_sample_ >= count_) sending_ = false;
  }
  return true;
}

}  // namespace hip::app
