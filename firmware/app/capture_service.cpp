// firmware/app/capture_service.cpp: see capture_service.hpp for the capture and its transfer.
#include "firmware/app/capture_service.hpp"

#include <algorithm>
#include <cmath>

#include "firmware/app/drive_binding.hpp"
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
  if (part != 5) {
    const std::size_t first = part < 5 ? 3 * part : 15;
    for (std::size_t k = 0; k < 3; ++k)
      put16(f, 2 + 2 * k, static_cast<std::uint16_t>(s.values[first + k]));
  } else {
    put16(f, 2, static_cast<std::uint16_t>(s.t_us));
    put16(f, 4, static_cast<std::uint16_t>(s.t_us >> 16));
    put16(f, 6, static_cast<std::uint16_t>(s.mode | std::uint16_t{s.flags} << 8));
  }
  return f;
}

MeasuredTorque measured_torque(const canopen::CanopenMaster& m) noexcept {
  MeasuredTorque t{};
  for (std::size_t i = 0; i < 3 && i < m.drive_count(); ++i) {
    const canopen::DriveFeedback& fb = m.feedback(i);
    if (!fb.torque_fresh) continue;
    t.motor[i] = static_cast<Real>(fb.torque_actual);
    t.measured = static_cast<std::uint8_t>(t.measured | 1u << i);
  }
  return t;
}

void CaptureService::probe(std::size_t arg, std::uint8_t seq, HostServer& host,
                           canopen::CanopenMaster& master) noexcept {
  const int drive = static_cast<int>(arg) - 1;  // kNoProbe for 0
  auto detail = [&] {
    return static_cast<std::uint32_t>(master.torque_probe() + 1) |
           static_cast<std::uint32_t>(master.torque_probe_target() + 1) << 8 |
           static_cast<std::uint32_t>(master.remapping()) << 16;
  };
  if (arg > 3 || arg > master.drive_count())
    return host.reply(host::id::kCaptureControl, seq, host::RefusalReason::kOutOfRange, detail());
  if (drive != master.torque_probe_target()) {
    for (std::size_t i = 0; i < master.drive_count(); ++i)
      if (!power_stage_off(master.feedback(i)))
        return host.reply(host::id::kCaptureControl, seq, host::RefusalReason::kWrongMode,
                          detail());
    if (!master.request_torque_probe(drive))
      return host.reply(host::id::kCaptureControl, seq, host::RefusalReason::kOutOfRange, detail());
  }
  host.reply(host::id::kCaptureControl, seq, host::RefusalReason::kAccepted, detail());
}

void CaptureService::decode(const hal::CanFrame& f, HostServer& host,
                            canopen::CanopenMaster& master) noexcept {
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
      fetch_parts_ = (1u << host::kCaptureParts) - 1;
      return host.reply(host::id::kCaptureControl, seq, host::RefusalReason::kAccepted,
                        static_cast<std::uint32_t>(n) | kCap);
    }
    case host::CaptureOp::kFetch:
      if (arg >= count_ && !(arg == 0 && count_ == 0))
        return host.reply(host::id::kCaptureControl, seq, host::RefusalReason::kOutOfRange,
                          static_cast<std::uint32_t>(count_) | kCap);
      tx_sample_ = arg;
      tx_part_ = 0;
      sending_ = count_ > 0 && fetch_parts_ != 0;
      if (sending_ && (fetch_parts_ & 1u) == 0) sending_ = next_part();
      return host.reply(host::id::kCaptureControl, seq, host::RefusalReason::kAccepted,
                        static_cast<std::uint32_t>(count_) | kCap);
    case host::CaptureOp::kTorqueProbe:
      return probe(arg, seq, host, master);
    case host::CaptureOp::kFetchParts:
      if (arg >= (1u << host::kCaptureParts))
        return host.reply(host::id::kCaptureControl, seq, host::RefusalReason::kOutOfRange, 0);
      sending_ = false;
      fetch_parts_ = arg == 0 ? static_cast<std::uint8_t>((1u << host::kCaptureParts) - 1)
                              : static_cast<std::uint8_t>(arg);
      return host.reply(host::id::kCaptureControl, seq, host::RefusalReason::kAccepted,
                        fetch_parts_);
    case host::CaptureOp::kStop:
      sending_ = false;
      return host.reply(host::id::kCaptureControl, seq, host::RefusalReason::kAccepted,
                        static_cast<std::uint32_t>(count_) | kCap);
  }
  host.reply(host::id::kCaptureControl, seq, host::RefusalReason::kUnknownCommand, 0);
}

void CaptureService::record(const control::TelemetryRecord<Real>& t, bool deadline_missed,
                            const MeasuredTorque& measured) noexcept {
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
    s.values[15 + k] = (measured.measured >> k & 1u) != 0
                           ? std::max(to_raw(measured.motor[k], torque), std::int16_t{-32767})
                           : kCaptureNotMeasured;
  }
  s.t_us = static_cast<std::uint32_t>((t.now_ns - t0_ns_) / 1000);
  s.mode = static_cast<std::uint8_t>(t.mode);
  s.flags = deadline_missed ? kCaptureDeadlineMiss : 0;
}

// The next part in fetch_parts_ after tx_part_, moving on to the next sample past the last part.
bool CaptureService::next_part() noexcept {
  do {
    if (++tx_part_ == host::kCaptureParts) {
      tx_part_ = 0;
      if (++tx_sample_ >= count_) return false;
    }
  } while ((fetch_parts_ >> tx_part_ & 1u) == 0);
  return true;
}

bool CaptureService::next_frame(hal::CanFrame& out) noexcept {
  if (!sending_) return false;
  out = capture_data_frame(samples_[tx_sample_], tx_sample_, tx_part_);
  sending_ = next_part();
  return true;
}

}  // namespace hip::app
