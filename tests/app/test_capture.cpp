// tests/app/test_capture.cpp: the full-rate capture (firmware/app/capture_service.hpp) in the
// controller node against three emulated EPOS4 drives in lockstep: armed during a move, every
// cycle is recorded with stamps one period apart and the values the cycle computed (to the
// frames' resolution); the fetch sends every sample's seven parts in order, at most one host frame
// per period (the host budget of the bus load); a fetch from the middle resends from there; an
// arm beyond the capacity and a fetch beyond the recorded samples are refused. The torque probe:
// remapped with the drives disabled (refused while enabled; enable refused while it runs; no
// feedback fault meanwhile), the probed drive's actual torque is in part 6 of every sample, the
// others' are "not measured"; a fetch-parts mask sends only those parts; while the probe runs
// the host frame comes every other period at most.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "firmware/app/capture_service.hpp"
#include "node_rig.hpp"

namespace hip::app {
namespace {

using canopen::cia402::State;
using control::Mode;
using host::CaptureOp;
using host::Command;
using host::RefusalReason;
using test::HostReplyView;
using test::NodeRig;

class CaptureTest : public ::testing::Test {
 protected:
  void bring_up() {
    ASSERT_TRUE(rig.start_up());
    rig.command(Command::kEnable, 1);
    HostReplyView r;
    ASSERT_TRUE(rig.await_reply(host::id::kCommand, 1, r));
    ASSERT_EQ(r.result, RefusalReason::kAccepted);
    ASSERT_TRUE(
        rig.run_until([&] { return rig.node().controller().mode() == Mode::kEnabled; }, 500));
  }
  // Makes `drive` the torque probe, polling until its remap is done; the last reply.
  HostReplyView set_probe(std::uint16_t drive, std::uint8_t& seq) {
    HostReplyView r;
    for (int k = 0; k < 200; ++k) {
      r = request(CaptureOp::kTorqueProbe, seq++, drive);
      if (r.result != RefusalReason::kAccepted || (r.detail >> 16) == 0) break;
      rig.run(5);
    }
    return r;
  }
  HostReplyView request(CaptureOp op, std::uint8_t seq, std::uint16_t arg) {
    rig.send(capture_control_frame(op, seq, arg));
    HostReplyView r;
    EXPECT_TRUE(rig.await_reply(host::id::kCaptureControl, seq, r)) << "no reply to op " << int(op);
    return r;
  }
  NodeRig rig;
};

constexpr std::size_t kSamples = 300;
// Cyclic and host bits per period over 2000 periods of a fetch with the torque probe on (measured;
// the host frame steps aside in heartbeat periods too, so it is below the calculator's 652.5).
constexpr double kMeasuredProbeBitsPerPeriod = 629.8;

TEST_F(CaptureTest, EveryCycleOfAMoveIsRecordedOnePeriodApart) {
  bring_up();
  rig.move(0.05, -0.03, 0.02, 20, 0.5);
  HostReplyView r = request(CaptureOp::kArm, 21, kSamples);
  ASSERT_EQ(r.result, RefusalReason::kAccepted);
  EXPECT_EQ(r.detail & 0xFFFFu, kSamples);
  EXPECT_EQ(r.detail >> 16, kCaptureCapacity);
  const CaptureService& cap = rig.node().capture();
  bool compared_last = false;
  while (cap.recording()) {
    rig.cycle();
    if (cap.recorded() == kSamples) {  // the cycle that recorded the last sample
      const auto& t = rig.node().output().telemetry;
      const CaptureSample& s = cap.sample(kSamples - 1);
      for (std::size_t k = 0; k < 3; ++k) {
        EXPECT_NEAR(s.values[0 + k] * host::kAngleScale, t.theta_desired[k],
                    0.5 * host::kAngleScale);
        EXPECT_NEAR(s.values[3 + k] * host::kAngleScale, t.theta[k], 0.5 * host::kAngleScale);
        EXPECT_NEAR(s.values[6 + k] * host::kRateScale, t.thetadot_desired[k],
                    0.5 * host::kRateScale);
        EXPECT_NEAR(s.values[9 + k] * host::kRateScale, t.thetadot[k], 0.5 * host::kRateScale);
        EXPECT_NEAR(s.values[12 + k] * host::kTorqueScale, t.torque[k], 0.5 * host::kTorqueScale);
      }
      compared_last = true;
    }
  }
  ASSERT_TRUE(compared_last);
  rig.run(5);
  EXPECT_EQ(cap.recorded(), kSamples);  // stops at the count armed
  bool moved = false;
  for (std::size_t i = 0; i < kSamples; ++i) {
    EXPECT_EQ(cap.sample(i).t_us, i * 1000) << "sample " << i;
    EXPECT_EQ(cap.sample(i).flags, 0) << "sample " << i;
    moved |= cap.sample(i).mode == static_cast<std::uint8_t>(Mode::kMoving) &&
             cap.sample(i).values[6] != 0;
  }
  EXPECT_TRUE(moved) << "the capture holds no moving cycle";
}

TEST_F(CaptureTest, FetchSendsEveryPartInOrderAtOneHostFramePerPeriod) {
  bring_up();
  ASSERT_EQ(request(CaptureOp::kArm, 30, kSamples).result, RefusalReason::kAccepted);
  rig.run(kSamples + 2);
  const CaptureService& cap = rig.node().capture();
  ASSERT_EQ(cap.recorded(), kSamples);
  rig.bus_rx().clear();
  const HostReplyView r = request(CaptureOp::kFetch, 31, 0);
  ASSERT_EQ(r.result, RefusalReason::kAccepted);
  EXPECT_EQ(r.detail & 0xFFFFu, kSamples);
  std::vector<hal::CanFrame> data;
  int cycles = 0;
  for (; cycles < 20000 && data.size() < kSamples * host::kCaptureParts; ++cycles) {
    const std::size_t before = rig.bus_rx().size();
    rig.cycle();
    int host_frames = 0;
    for (std::size_t k = before; k < rig.bus_rx().size(); ++k) {
      const hal::CanFrame& f = rig.bus_rx()[k];
      host_frames += f.id >= host::id::kReply && f.id <= host::id::kStatusRefusals;
      if (f.id == host::id::kCaptureData) data.push_back(f);
    }
    ASSERT_LE(host_frames, 1) << "cycle " << cycles << " of the fetch";
  }
  ASSERT_EQ(data.size(), kSamples * host::kCaptureParts);
  for (std::size_t n = 0; n < data.size(); ++n) {
    const std::size_t i = n / host::kCaptureParts, part = n % host::kCaptureParts;
    const hal::CanFrame want = capture_data_frame(cap.sample(i), i, part);
    EXPECT_EQ(data[n].data, want.data) << "sample " << i << " part " << part;
    EXPECT_EQ(std::size_t{data[n].data[0]} | std::size_t{data[n].data[1]} << 8, i * 8 + part);
  }
  // One frame in each period without a heartbeat or an event-timer PDO: the measured share (the
  // controller's heartbeat every 5 ms and each drive's every 10 ms leave half the periods quiet).
  EXPECT_NEAR(double(data.size()) / cycles, 0.500, 0.005);
  rig.run(50);  // and then nothing more
  std::size_t after = 0;
  for (const hal::CanFrame& f : rig.bus_rx()) after += f.id == host::id::kCaptureData;
  EXPECT_EQ(after, data.size());
}

TEST_F(CaptureTest, FetchFromTheMiddleAndRefusals) {
  bring_up();
  EXPECT_EQ(request(CaptureOp::kArm, 40, kCaptureCapacity + 1).result, RefusalReason::kOutOfRange);
  ASSERT_EQ(request(CaptureOp::kArm, 41, 20).result, RefusalReason::kAccepted);
  rig.run(25);
  EXPECT_EQ(request(CaptureOp::kFetch, 42, 20).result, RefusalReason::kOutOfRange);
  rig.bus_rx().clear();
  ASSERT_EQ(request(CaptureOp::kFetch, 43, 17).result, RefusalReason::kAccepted);
  rig.run(100);
  std::vector<std::size_t> slots;
  for (const hal::CanFrame& f : rig.bus_rx())
    if (f.id == host::id::kCaptureData)
      slots.push_back(std::size_t{f.data[0]} | std::size_t{f.data[1]} << 8);
  ASSERT_EQ(slots.size(), 3 * host::kCaptureParts);
  EXPECT_EQ(slots.front(), 17 * 8);
  EXPECT_EQ(slots.back(), 19 * 8 + 6);
  EXPECT_EQ(request(CaptureOp::kStop, 44, 0).result, RefusalReason::kAccepted);
  rig.send(capture_control_frame(static_cast<CaptureOp>(9), 45, 0));
  HostReplyView r;
  ASSERT_TRUE(rig.await_reply(host::id::kCaptureControl, 45, r));
  EXPECT_EQ(r.result, RefusalReason::kUnknownCommand);
}

TEST_F(CaptureTest, TorqueProbeRecordsTheProbedDrivesActualTorque) {
  ASSERT_TRUE(rig.start_up());
  ASSERT_EQ(request(CaptureOp::kTorqueProbe, 50, 4).result, RefusalReason::kOutOfRange);
  HostReplyView r = request(CaptureOp::kTorqueProbe, 51, 2);
  ASSERT_EQ(r.result, RefusalReason::kAccepted);
  EXPECT_EQ((r.detail >> 8) & 0xFFu, 2u);
  rig.command(Command::kEnable, 52);  // while the remap runs: refused, busy
  ASSERT_TRUE(rig.await_reply(host::id::kCommand, 52, r));
  EXPECT_EQ(r.result, RefusalReason::kBusy);
  std::uint8_t seq = 53;
  r = set_probe(2, seq);
  ASSERT_EQ(r.result, RefusalReason::kAccepted);
  ASSERT_EQ(r.detail, 2u | 2u << 8) << "remap not finished";
  EXPECT_NE(rig.node().controller().mode(), Mode::kFault)
      << control::fault_name(rig.node().controller().supervisor().fault(0).code);
  rig.command(Command::kEnable, seq);
  ASSERT_TRUE(rig.await_reply(host::id::kCommand, seq++, r));
  ASSERT_EQ(r.result, RefusalReason::kAccepted);
  ASSERT_TRUE(rig.run_until([&] { return rig.node().controller().mode() == Mode::kEnabled; }, 500));
  EXPECT_EQ(request(CaptureOp::kTorqueProbe, seq++, 1).result, RefusalReason::kWrongMode);
  rig.move(0.1, -0.05, 0.05, seq, 0.4);
  ASSERT_TRUE(rig.await_reply(host::id::kMove, seq++, r));
  ASSERT_EQ(r.result, RefusalReason::kAccepted);
  ASSERT_EQ(request(CaptureOp::kArm, seq++, kSamples).result, RefusalReason::kAccepted);
  rig.run(kSamples + 2);
  const CaptureService& cap = rig.node().capture();
  ASSERT_EQ(cap.recorded(), kSamples);
  double worst = 0, peak = 0;
  for (std::size_t i = 0; i < kSamples; ++i) {
    const CaptureSample& s = cap.sample(i);
    EXPECT_EQ(s.values[15], kCaptureNotMeasured) << "sample " << i;
    EXPECT_EQ(s.values[17], kCaptureNotMeasured) << "sample " << i;
    ASSERT_NE(s.values[16], kCaptureNotMeasured) << "sample " << i;
    // The torque commanded two cycles before (applied at the next SYNC, latched at the one
    // after) is what the drive's current loop delivers.
    if (i >= 2)
      worst = std::max(worst, std::abs(double(s.values[16] - cap.sample(i - 2).values[13])));
    peak = std::max(peak, std::abs(double(s.values[16])));
  }
  // The rig's unloaded motors need little torque: 3 counts (0.3 mN m) at the peak of this move.
  EXPECT_GE(peak, 3) << "the move asked for no torque";
  // 6077 is per mille of 6076 (0.151 mN m: 1.5 counts), rounded by the drive, then by the capture.
  EXPECT_LE(worst, 1);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(rig.node().master().feedback(i).tpdo_missed, 0u);
}

// While the probe runs, a host frame never follows one in the next period, so the load with
// host traffic measured on the medium over a fetch is the calculator's 652.5 bits per period at
// most (bus_load.hpp), not the 720 of a host frame in every period.
TEST_F(CaptureTest, TorqueProbeSendsAHostFrameEveryOtherPeriodAtMost) {
  ASSERT_TRUE(rig.start_up());
  std::uint8_t seq = 70;
  const HostReplyView r = set_probe(1, seq);
  ASSERT_EQ(r.result, RefusalReason::kAccepted);
  ASSERT_EQ(r.detail, 1u | 1u << 8) << "remap not finished";
  ASSERT_EQ(request(CaptureOp::kArm, seq++, kSamples).result, RefusalReason::kAccepted);
  rig.run(kSamples + 2);
  ASSERT_EQ(request(CaptureOp::kFetch, seq++, 0).result, RefusalReason::kAccepted);
  rig.bus_rx().clear();
  const canopen::BusLoad calc =
      canopen::cyclic_bus_load(rig.node().master().with_torque_probe(canopen::bus_load_input(
          rig.config().master, rig.config().bitrate, rig.config().period, host::kFramesPerPeriod)));
  ASSERT_DOUBLE_EQ(calc.with_host_bits, 652.5);
  constexpr int kCycles = 2000;
  int host_periods = 0, adjacent = 0;
  double cyclic_and_host_bits = 0;
  bool last = false;
  for (int c = 0; c < kCycles; ++c) {
    const std::size_t before = rig.bus_rx().size();
    rig.cycle();
    int host_frames = 0;
    for (std::size_t k = before; k < rig.bus_rx().size(); ++k) {
      const hal::CanFrame& f = rig.bus_rx()[k];
      const bool host_frame = f.id >= host::id::kReply && f.id <= host::id::kStatusRefusals;
      const bool cyclic = f.id == 0x080 || (f.id >= 0x181 && f.id <= 0x183) ||
                          (f.id >= 0x201 && f.id <= 0x203);  // SYNC, TPDO1, RPDO1
      host_frames += host_frame;
      if (host_frame || cyclic) cyclic_and_host_bits += canopen::frame_bits_worst(f.len);
    }
    ASSERT_LE(host_frames, 1) << "cycle " << c;
    adjacent += last && host_frames == 1;
    host_periods += host_frames;
    last = host_frames == 1;
  }
  EXPECT_EQ(adjacent, 0);
  const double per_period = cyclic_and_host_bits / kCycles;
  std::printf("torque probe: host frames in %d of %d periods, %.1f bits per period\n", host_periods,
              kCycles, per_period);
  EXPECT_LE(per_period, calc.with_host_bits);
  EXPECT_NEAR(per_period, kMeasuredProbeBitsPerPeriod, 0.5);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(rig.node().master().feedback(i).tpdo_missed, 0u);
}

TEST_F(CaptureTest, FetchPartsSendsOnlyTheMaskedParts) {
  bring_up();
  ASSERT_EQ(request(CaptureOp::kArm, 60, 10).result, RefusalReason::kAccepted);
  rig.run(12);
  EXPECT_EQ(request(CaptureOp::kFetchParts, 61, 1u << 7).result, RefusalReason::kOutOfRange);
  const std::uint16_t mask = 1u << 1 | 1u << 5 | 1u << 6;
  ASSERT_EQ(request(CaptureOp::kFetchParts, 62, mask).result, RefusalReason::kAccepted);
  rig.bus_rx().clear();
  ASSERT_EQ(request(CaptureOp::kFetch, 63, 0).result, RefusalReason::kAccepted);
  rig.run(200);
  std::vector<std::size_t> slots;
  for (const hal::CanFrame& f : rig.bus_rx())
    if (f.id == host::id::kCaptureData)
      slots.push_back(std::size_t{f.data[0]} | std::size_t{f.data[1]} << 8);
  ASSERT_EQ(slots.size(), 30u);
  for (std::size_t n = 0; n < slots.size(); ++n)
    EXPECT_EQ(slots[n], (n / 3) * 8 + std::size_t{n % 3 == 0 ? 1u : n % 3 == 1 ? 5u : 6u});
}

}  // namespace
}  // namespace hip::app
