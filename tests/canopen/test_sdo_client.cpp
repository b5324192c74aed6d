// tests/canopen/test_sdo_client.cpp: the SDO client's frames byte by byte (CiA 301 7.2.4.3):
// expedited and segmented download and upload, server aborts, protocol errors, timeouts.
#include <gtest/gtest.h>

#include <array>
#include <string_view>

#include "firmware/canopen/sdo_client.hpp"
#include "tests/canopen/recording_bus.hpp"

namespace hip::canopen {
namespace {

using test::frame;
using test::RecordingBus;
constexpr NodeId kNode = 2;
constexpr std::uint32_t kTx = 0x600 + kNode;
constexpr std::uint32_t kRx = 0x580 + kNode;

void expect_bytes(const hal::CanFrame& f, std::uint32_t id, std::array<std::uint8_t, 8> d) {
  EXPECT_EQ(f.id, id);
  EXPECT_EQ(f.len, 8);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(f.data[i], d[i]) << "byte " << i;
}

TEST(CanopenSdoClient, ExpeditedDownloadOfEachSize) {
  RecordingBus bus;
  SdoClient c(bus, kNode);
  const std::array<std::pair<std::uint8_t, std::uint8_t>, 4> sizes{
      {{1, 0x2F}, {2, 0x2B}, {3, 0x27}, {4, 0x23}}};
  for (auto [n, cmd] : sizes) {
    ASSERT_TRUE(c.download_u32({0x6060, 0}, 0x0403020A, n, 0));
    const hal::CanFrame f = bus.take_last();
    std::array<std::uint8_t, 8> want{cmd, 0x60, 0x60, 0x00, 0, 0, 0, 0};
    for (int i = 0; i < n; ++i)
      want[4 + i] = std::array<std::uint8_t, 4>{0x0A, 0x02, 0x03, 0x04}[i];
    expect_bytes(f, kTx, want);
    EXPECT_TRUE(c.busy());
    EXPECT_TRUE(c.process(frame(kRx, {0x60, 0x60, 0x60, 0x00, 0, 0, 0, 0}), 1));
    EXPECT_EQ(c.state(), SdoState::kDone);
  }
}

TEST(CanopenSdoClient, ExpeditedUpload) {
  RecordingBus bus;
  SdoClient c(bus, kNode);
  ASSERT_TRUE(c.upload({0x6041, 0}, 0));
  expect_bytes(bus.take_last(), kTx, {0x40, 0x41, 0x60, 0x00, 0, 0, 0, 0});
  c.process(frame(kRx, {0x4B, 0x41, 0x60, 0x00, 0x40, 0x02, 0, 0}), 1);
  ASSERT_EQ(c.state(), SdoState::kDone);
  EXPECT_EQ(c.data().size(), 2u);
  EXPECT_EQ(c.data_u32(), 0x0240u);
}

TEST(CanopenSdoClient, SegmentedUpload) {
  RecordingBus bus;
  SdoClient c(bus, kNode);
  ASSERT_TRUE(c.upload({0x1008, 0}, 0));
  bus.sent.clear();
  // "hipjoint EPOS4" = 14 bytes: 7 + 7, the last segment with n = 0, c = 1.
  c.process(frame(kRx, {0x41, 0x08, 0x10, 0x00, 14, 0, 0, 0}), 1);
  expect_bytes(bus.take_last(), kTx, {0x60, 0, 0, 0, 0, 0, 0, 0});
  c.process(frame(kRx, {0x00, 'h', 'i', 'p', 'j', 'o', 'i', 'n'}), 2);
  expect_bytes(bus.take_last(), kTx, {0x70, 0, 0, 0, 0, 0, 0, 0});
  c.process(frame(kRx, {0x11, 't', ' ', 'E', 'P', 'O', 'S', '4'}), 3);
  EXPECT_TRUE(bus.sent.empty());
  ASSERT_EQ(c.state(), SdoState::kDone);
  const auto d = c.data();
  EXPECT_EQ(std::string_view(reinterpret_cast<const char*>(d.data()), d.size()), "hipjoint EPOS4");
}

TEST(CanopenSdoClient, SegmentedUploadShortLastSegment) {
  RecordingBus bus;
  SdoClient c(bus, kNode);
  c.upload({0x1008, 0}, 0);
  c.process(frame(kRx, {0x41, 0x08, 0x10, 0x00, 5, 0, 0, 0}), 1);
  // 5 bytes: n = 2 unused, c = 1 -> 0x00 | 2 << 1 | 1 = 0x05
  c.process(frame(kRx, {0x05, 'E', 'P', 'O', 'S', '4', 0, 0}), 2);
  ASSERT_EQ(c.state(), SdoState::kDone);
  EXPECT_EQ(c.data().size(), 5u);
}

TEST(CanopenSdoClient, SegmentedDownload) {
  RecordingBus bus;
  SdoClient c(bus, kNode);
  const std::array<std::uint8_t, 10> data{1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  ASSERT_TRUE(c.download({0x2100, 3}, data, 0));
  expect_bytes(bus.take_last(), kTx, {0x21, 0x00, 0x21, 0x03, 10, 0, 0, 0});
  c.process(frame(kRx, {0x60, 0x00, 0x21, 0x03, 0, 0, 0, 0}), 1);
  expect_bytes(bus.take_last(), kTx, {0x00, 1, 2, 3, 4, 5, 6, 7});
  c.process(frame(kRx, {0x20, 0, 0, 0, 0, 0, 0, 0}), 2);
  // 3 bytes left: t = 1, n = 4, c = 1 -> 0x10 | 0x08 | 0x01 = 0x19
  expect_bytes(bus.take_last(), kTx, {0x19, 8, 9, 10, 0, 0, 0, 0});
  c.process(frame(kRx, {0x30, 0, 0, 0, 0, 0, 0, 0}), 3);
  EXPECT_EQ(c.state(), SdoState::kDone);
  EXPECT_TRUE(bus.sent.empty());
}

TEST(CanopenSdoClient, ServerAbortIsReportedByName) {
  RecordingBus bus;
  SdoClient c(bus, kNode);
  c.download_u32({0x6064, 0}, 5, 4, 0);
  bus.sent.clear();
  c.process(frame(kRx, {0x80, 0x64, 0x60, 0x00, 0x02, 0x00, 0x01, 0x06}), 1);
  EXPECT_EQ(c.state(), SdoState::kFailed);
  EXPECT_EQ(c.result().error, SdoError::kServerAbort);
  EXPECT_EQ(c.result().abort, SdoAbort::kReadOnly);
  EXPECT_EQ(sdo_abort_name(c.result().abort), "attempt to write a read-only object");
  EXPECT_TRUE(bus.sent.empty());  // an abort is not answered
}

TEST(CanopenSdoClient, TimeoutSendsAbort) {
  RecordingBus bus;
  SdoClient c(bus, kNode, 10'000'000);
  c.upload({0x6041, 0}, 1000);
  bus.sent.clear();
  c.poll(1000 + 9'999'999);
  EXPECT_TRUE(c.busy());
  c.poll(1000 + 10'000'000);
  EXPECT_EQ(c.state(), SdoState::kFailed);
  EXPECT_EQ(c.result().error, SdoError::kTimeout);
  expect_bytes(bus.take_last(), kTx, {0x80, 0x41, 0x60, 0x00, 0x00, 0x00, 0x04, 0x05});
}

TEST(CanopenSdoClient, ToggleErrorAborts) {
  RecordingBus bus;
  SdoClient c(bus, kNode);
  c.upload({0x1008, 0}, 0);
  c.process(frame(kRx, {0x41, 0x08, 0x10, 0x00, 14, 0, 0, 0}), 1);
  bus.sent.clear();
  c.process(frame(kRx, {0x10, 'h', 'i', 'p', 'j', 'o', 'i', 'n'}), 2);  // toggle 1 first: wrong
  EXPECT_EQ(c.result().abort, SdoAbort::kToggleNotAlternated);
  expect_bytes(bus.take_last(), kTx, {0x80, 0x08, 0x10, 0x00, 0x00, 0x00, 0x03, 0x05});
}

TEST(CanopenSdoClient, ProtocolErrorsAbort) {
  RecordingBus bus;
  SdoClient c(bus, kNode);
  // Wrong multiplexer in the answer.
  c.upload({0x6041, 0}, 0);
  c.process(frame(kRx, {0x4B, 0x40, 0x60, 0x00, 0, 0, 0, 0}), 1);
  EXPECT_EQ(c.result().error, SdoError::kProtocol);
  EXPECT_EQ(c.result().abort, SdoAbort::kBadCommand);
  // Download answered like an upload.
  c.download_u32({0x6060, 0}, 10, 1, 2);
  c.process(frame(kRx, {0x4F, 0x60, 0x60, 0x00, 10, 0, 0, 0}), 3);
  EXPECT_EQ(c.result().error, SdoError::kProtocol);
  // Short frame.
  c.upload({0x6041, 0}, 4);
  c.process(frame(kRx, {0x4B, 0x41, 0x60}), 5);
  EXPECT_EQ(c.result().error, SdoError::kProtocol);
  // A segmented upload larger than the buffer.
  c.upload({0x1008, 0}, 6);
  c.process(frame(kRx, {0x41, 0x08, 0x10, 0x00, 200, 0, 0, 0}), 7);
  EXPECT_EQ(c.result().error, SdoError::kTooLarge);
  EXPECT_EQ(c.result().abort, SdoAbort::kOutOfMemory);
}

TEST(CanopenSdoClient, IgnoresOtherNodesAndRefusesWhileBusy) {
  RecordingBus bus;
  SdoClient c(bus, kNode);
  c.upload({0x6041, 0}, 0);
  EXPECT_FALSE(c.process(frame(0x583, {0x4B, 0x41, 0x60, 0x00, 0, 0, 0, 0}), 1));
  EXPECT_TRUE(c.busy());
  EXPECT_FALSE(c.upload({0x6064, 0}, 1));
  EXPECT_TRUE(c.busy());  // the transfer in progress is not disturbed
  c.process(frame(kRx, {0x4B, 0x41, 0x60, 0x00, 0x40, 0, 0, 0}), 2);
  EXPECT_EQ(c.state(), SdoState::kDone);
}

TEST(CanopenSdoClient, SendFailureIsReported) {
  RecordingBus bus;
  bus.refuse_sends = true;
  SdoClient c(bus, kNode);
  EXPECT_FALSE(c.upload({0x6041, 0}, 0));
  EXPECT_EQ(c.result().error, SdoError::kSendFailed);
  SdoClient unattached;
  EXPECT_FALSE(unattached.upload({0x6041, 0}, 0));
}

}  // namespace
}  // namespace hip::canopen
