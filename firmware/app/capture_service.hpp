// firmware/app/capture_service.hpp: the full-rate capture, every control cycle's desired and
// measured motor angles and rates, the commanded torques and the drives' actual torques (6077,
// from the drive that is the torque probe), recorded in the node and fetched by the host after the
// run (HostCaptureControl / CaptureData in host_protocol.hpp).
//
// Why a capture and not a faster status stream: the cyclic exchange already takes 56.5 % of the
// 1 Mbit/s bus and the host protocol one 8-byte frame per period on top (bus_load.hpp); one
// cycle's 15 values need 5 frames, so no stream of every cycle fits. Recorded in RAM and sent
// afterwards at the host budget (one frame in each period without other event traffic, instead
// of the status frames), the bus load is the one it always is. The price: the record is bounded
// by RAM (kCaptureCapacity samples) and its fetch takes kCaptureParts periods per sample.
//
// Arm (arg = cycles, 0 = the capacity): from the next cycle on, every cycle is recorded, without
// gaps, until that many are. Each sample holds the cycle start relative to the first sample's
// (microseconds: the host checks that it rises by one period, and sees a late cycle) and the mode.
// Fetch (arg = first sample): the recorded samples from there are sent as CaptureData, part by
// part; the host re-fetches from a sample whose frame it did not get. Stop ends a fetch.
// Replies: ControllerReply with command_id 0x68B (arm: detail = cycles armed | capacity << 16;
// fetch: detail = samples recorded | capacity << 16; refused with kOutOfRange for a fetch beyond
// the recorded samples or an arm beyond the capacity, kUnknownCommand for another op).
// Torque probe (arg = drive 1-3, 0 none): the master maps 6077 into that drive's TPDO1
// (canopen_master.hpp; one drive at a time keeps the cyclic bus load within its budget:
// pdo_layout.hpp), so its actual torque is in part 6 of every sample from then on; the other
// drives' are kCaptureNotMeasured. Accepted only while every drive's power stage is off (kWrongMode
// otherwise: a remap takes the drive out of the cycle); the remap runs in the following cycles, and
// the node refuses enable and home until it is done. The same op with the same drive polls it:
// detail = drive now | drive requested << 8 | remapping << 16.
// Fetch parts (arg = a mask of parts, bit p = part p; 0 = all): which parts later fetches send
// (a rig's identification needs 3 of the 7: the fetch takes that much less time); arm resets it.
// Values are stored as the frames carry them (int16 in the host protocol's scales), so the RAM a
// sample takes is what it sends: 42 bytes.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "firmware/app/host_protocol.hpp"
#include "firmware/app/real.hpp"
#include "firmware/canopen/canopen_master.hpp"
#include "firmware/control/telemetry.hpp"
#include "hal/can.hpp"

namespace hip::app {

class HostServer;

// The slot field's 13 bits of sample index bound the capacity at 8192 (8.2 s at 1 kHz). The MCU
// keeps 512 (18 KB of its 128 KB SRAM, 0.5 s: a periodic excitation is captured a period at a
// time).
#if defined(HIP_APP_SMALL_RAM)
inline constexpr std::size_t kCaptureCapacity = 512;
#else
inline constexpr std::size_t kCaptureCapacity = 8192;
#endif
static_assert(kCaptureCapacity <= 8192, "the slot field holds 13 bits of sample index");

// Part 6's value for a drive whose actual torque was not in this cycle's TPDO1.
inline constexpr std::int16_t kCaptureNotMeasured = -32768;
inline constexpr std::size_t kCaptureTorqueActualPart = 6;

struct CaptureSample {
  // parts 0-4 and 6 (values 15-17), three motors each (host protocol scales)
  std::array<std::int16_t, 18> values{};
  std::uint32_t t_us = 0;  // cycle start since the first sample's
  std::uint8_t mode = 0;
  std::uint8_t flags = 0;  // bit 0: this cycle missed its deadline
};

inline constexpr std::uint8_t kCaptureDeadlineMiss = 1u << 0;

// The drives' actual motor-shaft torques of this cycle (N m; bit i of `measured`: motor i's came
// with this SYNC), from the master's 6077 (motor shaft, like every torque up to the per-mille
// edge).
struct MeasuredTorque {
  std::array<Real, 3> motor{};
  std::uint8_t measured = 0;
};
MeasuredTorque measured_torque(const canopen::CanopenMaster& m) noexcept;

// The host's control frame (hipctl, the tests).
inline hal::CanFrame capture_control_frame(host::CaptureOp op, std::uint8_t seq,
                                           std::uint16_t arg) noexcept {
  hal::CanFrame f = host::make_frame(*host::find_message(host::id::kCaptureControl));
  f.data[0] = static_cast<std::uint8_t>(op);
  f.data[1] = seq;
  f.data[2] = static_cast<std::uint8_t>(arg);
  f.data[3] = static_cast<std::uint8_t>(arg >> 8);
  return f;
}

// One CaptureData frame: part `part` (0..kCaptureParts-1) of sample `index`.
hal::CanFrame capture_data_frame(const CaptureSample& s, std::size_t index,
                                 std::size_t part) noexcept;

class CaptureService {
 public:
  static constexpr bool owns(std::uint32_t can_id) noexcept {
    return can_id == host::id::kCaptureControl;
  }
  void decode(const hal::CanFrame& f, HostServer& host, canopen::CanopenMaster& master) noexcept;
  // Every cycle, after the control step: records it if armed.
  void record(const control::TelemetryRecord<Real>& t, bool deadline_missed,
              const MeasuredTorque& torque = {}) noexcept;
  // The next CaptureData frame of a fetch, if one is streaming.
  bool next_frame(hal::CanFrame& out) noexcept;

  bool recording() const noexcept { return count_ < target_; }
  std::size_t recorded() const noexcept { return count_; }
  const CaptureSample& sample(std::size_t i) const noexcept { return samples_[i]; }

 private:
  std::array<CaptureSample, kCaptureCapacity> samples_{};
  std::size_t count_ = 0, target_ = 0;
  std::int64_t t0_ns_ = 0;
  std::size_t tx_sample_ = 0, tx_part_ = 0;
  bool sending_ = false;
  std::uint8_t fetch_parts_ = (1u << host::kCaptureParts) - 1;  // bit p: part p is sent
  void probe(std::size_t arg, std::uint8_t seq, HostServer& host,
             canopen::CanopenMaster& master) noexcept;
  bool next_part() noexcept;  // tx_part_ to the next part to send; false past the last sample
};

}  // namespace hip::app
