// tests/epos/drive_harness.hpp: one emulated EPOS4 with a SimpleMotor on a recording sink, driven
// in virtual time (100 us steps, the epos-sim rate), plus helpers that speak raw CANopen frames
// (SDO, NMT, SYNC, PDO) so the tests exercise the drive exactly as a master on the bus would.
#pragma once

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "firmware/canopen/cia301.hpp"
#include "firmware/canopen/cia402.hpp"
#include "firmware/canopen/epos4_objects.hpp"
#include "sim/epos/epos4_drive.hpp"
#include "sim/epos/simple_motor.hpp"

namespace hip::sim::epos::test {

using canopen::SdoAbort;
using Payload = std::array<std::uint8_t, 8>;

inline hal::CanFrame make_frame(std::uint32_t id, std::vector<std::uint8_t> bytes) {
  hal::CanFrame f;
  f.id = id;
  f.len = static_cast<std::uint8_t>(bytes.size());
  for (std::size_t i = 0; i < bytes.size() && i < 8; ++i) f.data[i] = bytes[i];
  return f;
}

inline std::uint32_t abort_code(const Payload& p) {
  return p[0] != canopen::sdo::kAbort
             ? 0u
             : std::uint32_t{p[4]} | (std::uint32_t{p[5]} << 8) | (std::uint32_t{p[6]} << 16) |
                   (std::uint32_t{p[7]} << 24);
}

struct Harness {
  static constexpr hal::Nanos kDt = 100'000;

  explicit Harness(canopen::NodeId node = 1, DriveConfig cfg = {})
      : node_id(node), drive(node, out, cfg) {
    drive.power_on(now);
    step();
  }

  // Steps the drive and motor; `tweak` may alter the feedback (fault tests).
  void step(int n = 1) {
    for (int i = 0; i < n; ++i) {
      motor.set_counts_per_turn(drive.encoder_counts_per_turn());
      MotorFeedback fb = motor.feedback();
      if (tweak) tweak(fb);
      const MotorCommand cmd = drive.step(now, kDt, fb);
      motor.advance(cmd, static_cast<double>(kDt) * 1e-9);
      now += kDt;
    }
  }
  void run_ms(double ms) { step(static_cast<int>(ms * 1e6 / static_cast<double>(kDt) + 0.5)); }

  void send(const hal::CanFrame& f) { drive.on_frame(f, now); }
  void send(std::uint32_t id, std::vector<std::uint8_t> bytes) {
    send(make_frame(id, std::move(bytes)));
  }

  std::vector<hal::CanFrame> take() {
    std::vector<hal::CanFrame> f = std::move(out.frames);
    out.frames.clear();
    return f;
  }
  // Removes and returns the frames with this COB-ID; the others stay queued.
  std::vector<hal::CanFrame> take_id(std::uint32_t id) {
    std::vector<hal::CanFrame> match, rest;
    for (const auto& f : out.frames) (f.id == id ? match : rest).push_back(f);
    out.frames = std::move(rest);
    return match;
  }

  // One SDO request; returns the single response (fails the test when there is not exactly one).
  std::optional<Payload> sdo_raw(std::vector<std::uint8_t> bytes) {
    take_id(canopen::cob::kSdoTx + node_id);
    send(canopen::cob::kSdoRx + node_id, std::move(bytes));
    const auto r = take_id(canopen::cob::kSdoTx + node_id);
    if (r.empty()) return std::nullopt;
    EXPECT_EQ(r.size(), 1u);
    EXPECT_EQ(r[0].len, 8);
    Payload p{};
    for (int i = 0; i < 8; ++i)
      p[static_cast<std::size_t>(i)] = r[0].data[static_cast<std::size_t>(i)];
    return p;
  }
  Payload sdo(std::vector<std::uint8_t> bytes) {
    auto p = sdo_raw(std::move(bytes));
    EXPECT_TRUE(p.has_value()) << "no SDO response";
    return p.value_or(Payload{});
  }

  // Expedited download of `size` bytes; returns the abort code (0 = accepted).
  std::uint32_t write(std::uint16_t index, std::uint8_t sub, std::int64_t value, int size) {
    const auto cmd = static_cast<std::uint8_t>(0x23 | ((4 - size) << 2));
    const auto u = static_cast<std::uint64_t>(value);
    std::vector<std::uint8_t> b{cmd,
                                static_cast<std::uint8_t>(index & 0xFF),
                                static_cast<std::uint8_t>(index >> 8),
                                sub,
                                0,
                                0,
                                0,
                                0};
    for (int i = 0; i < size; ++i)
      b[static_cast<std::size_t>(4 + i)] = static_cast<std::uint8_t>(u >> (8 * i));
    const Payload p = sdo(b);
    if (p[0] == canopen::sdo::kAbort) return abort_code(p);
    EXPECT_EQ(p[0], canopen::sdo::kDownloadInitiateResponse);
    return 0;
  }
  std::uint32_t write(canopen::ObjectAddress a, std::int64_t value, int size) {
    return write(a.index, a.sub, value, size);
  }
  // Expedited upload; the raw little-endian value (unsigned), or the abort code via `abort`.
  std::optional<std::uint32_t> read(std::uint16_t index, std::uint8_t sub,
                                    std::uint32_t* abort = nullptr) {
    const Payload p = sdo({0x40, static_cast<std::uint8_t>(index & 0xFF),
                           static_cast<std::uint8_t>(index >> 8), sub, 0, 0, 0, 0});
    if (p[0] == canopen::sdo::kAbort) {
      if (abort) *abort = abort_code(p);
      return std::nullopt;
    }
    return std::uint32_t{p[4]} | (std::uint32_t{p[5]} << 8) | (std::uint32_t{p[6]} << 16) |
           (std::uint32_t{p[7]} << 24);
  }
  std::optional<std::uint32_t> read(canopen::ObjectAddress a) { return read(a.index, a.sub); }

  void nmt(canopen::NmtCommand cs, std::uint8_t node = 0) {
    send(canopen::cob::kNmt, {static_cast<std::uint8_t>(cs), node});
  }
  void sync() { send(canopen::cob::kSync, {}); }
  void controlword(std::uint16_t cw) {
    ASSERT_EQ(write(canopen::od::kControlword, cw, 2), 0u);
    step();
  }

  canopen::NodeId node_id;
  FrameQueue out;
  Epos4Drive drive;
  SimpleMotor motor;
  hal::Nanos now = 0;
  std::function<void(MotorFeedback&)> tweak;
};

}  // namespace hip::sim::epos::test
