// tests/canopen/test_heartbeat_emcy.cpp: heartbeat consumer/producer, boot-up detection, EMCY
// consumer, NMT and SYNC frames.
#include <gtest/gtest.h>

#include "firmware/canopen/emcy_consumer.hpp"
#include "firmware/canopen/heartbeat.hpp"
#include "firmware/canopen/nmt.hpp"
#include "tests/canopen/recording_bus.hpp"

namespace hip::canopen {
namespace {

using test::frame;
constexpr hal::Nanos kMs = 1'000'000;

TEST(CanopenHeartbeat, BootUpThenStateThenLoss) {
  HeartbeatConsumer c(3, 50);
  EXPECT_FALSE(c.process(frame(0x702, {0x00}), 0).has_value());
  EXPECT_EQ(c.process(frame(0x703, {0x00}), 0), HeartbeatConsumer::Event::kBootUp);
  EXPECT_FALSE(c.check(100 * kMs));  // boot-up alone does not arm the watch
  EXPECT_EQ(c.process(frame(0x703, {0x7F}), 100 * kMs), HeartbeatConsumer::Event::kStateChange);
  EXPECT_EQ(c.process(frame(0x703, {0x7F}), 110 * kMs), HeartbeatConsumer::Event::kHeartbeat);
  EXPECT_FALSE(c.check(160 * kMs));
  EXPECT_TRUE(c.check(160 * kMs + 1));
  EXPECT_FALSE(c.check(170 * kMs));  // edge only
  EXPECT_TRUE(c.lost());
  EXPECT_EQ(c.process(frame(0x703, {0x05}), 200 * kMs), HeartbeatConsumer::Event::kStateChange);
  EXPECT_FALSE(c.lost());
  EXPECT_EQ(c.state(), NmtState::kOperational);
  EXPECT_EQ(c.losses(), 1u);
  EXPECT_EQ(c.process(frame(0x703, {0x05, 0x00}), 210 * kMs), HeartbeatConsumer::Event::kNone);
  EXPECT_EQ(c.malformed(), 1u);
}

TEST(CanopenHeartbeat, ProducerIsDriftFree) {
  test::RecordingBus bus;
  HeartbeatProducer p(0x7F, 10);
  EXPECT_TRUE(p.poll(bus, NmtState::kPreOperational, 3 * kMs));
  EXPECT_FALSE(p.poll(bus, NmtState::kPreOperational, 12 * kMs));
  EXPECT_TRUE(p.poll(bus, NmtState::kOperational, 13 * kMs + 500));
  EXPECT_TRUE(p.poll(bus, NmtState::kOperational, 23 * kMs));
  ASSERT_EQ(bus.sent.size(), 3u);
  EXPECT_EQ(bus.sent[0].id, 0x77Fu);
  EXPECT_EQ(bus.sent[0].data[0], 0x7F);
  EXPECT_EQ(bus.sent[1].data[0], 0x05);
}

TEST(CanopenEmcy, DecodesCodeRegisterAndName) {
  EmcyConsumer e(1);
  EXPECT_FALSE(e.process(frame(0x082, {0x30, 0x81, 0x11, 0, 0, 0, 0, 0}), 0));
  ASSERT_TRUE(e.process(frame(0x081, {0x30, 0x81, 0x11, 1, 2, 3, 4, 5}), 7));
  EXPECT_EQ(e.last().code, 0x8130);
  EXPECT_EQ(e.last().error_register, 0x11);
  EXPECT_EQ(e.last().manufacturer[4], 5);
  EXPECT_EQ(e.last().name(), "heartbeat error");
  EXPECT_EQ(e.count(), 1u);
  ASSERT_TRUE(e.process(frame(0x081, {0, 0, 0, 0, 0, 0, 0, 0}), 8));  // error reset
  EXPECT_EQ(e.last().code, 0);
  EXPECT_EQ(e.last_error().code, 0x8130);
  EXPECT_EQ(e.count(), 1u);
  EXPECT_FALSE(e.process(frame(0x081, {0x10, 0x23}), 9));
  EXPECT_EQ(e.malformed(), 1u);
  EXPECT_EQ(emcy_name(0x2310), "overcurrent");
  EXPECT_EQ(emcy_name(0x1234), "unknown EMCY code");
}

TEST(CanopenNmt, FramesAndSync) {
  const hal::CanFrame s = nmt_frame(NmtCommand::kStart, 2);
  EXPECT_EQ(s.id, 0u);
  EXPECT_EQ(s.len, 2);
  EXPECT_EQ(s.data[0], 0x01);
  EXPECT_EQ(s.data[1], 2);
  EXPECT_EQ(nmt_frame(NmtCommand::kResetCommunication, 0).data[0], 0x82);
  test::RecordingBus bus;
  SyncProducer sync;
  sync.produce(bus);
  ASSERT_EQ(bus.sent.size(), 1u);
  EXPECT_EQ(bus.sent[0].id, 0x80u);
  EXPECT_EQ(bus.sent[0].len, 0);
  bus.refuse_sends = true;
  sync.produce(bus);
  EXPECT_EQ(sync.sent(), 1u);
  EXPECT_EQ(sync.failed(), 1u);
}

}  // namespace
}  // namespace hip::canopen
