// tests/host_tools/test_capture_client.cpp: hipctl's wait for a full-rate capture
// (host_tools/hipctl/capture_client.hpp, wait_captured) against a controller whose record lags
// the wall clock, as a controller process on a loaded host does when it skips missed ticks: the
// wait takes the record once it is complete however late, and returns the short count of a
// record that stopped growing instead of waiting on.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <deque>
#include <memory>

#include "firmware/app/capture_service.hpp"
#include "firmware/app/host_protocol.hpp"
#include "host_tools/hipctl/capture_client.hpp"
#include "host_tools/hipctl/host_client.hpp"
#include "tests/host_tools/reply_queue_bus.hpp"

namespace hip::tools {
namespace {

namespace host = app::host;

// The controller's capture count: `per_ask` more samples each time hipctl asks, up to `ends_at`.
class LaggingRecordBus final : public test::ReplyQueueBus {
 public:
  LaggingRecordBus(std::size_t per_ask, std::size_t ends_at)
      : ReplyQueueBus("test:lagging-record"), per_ask_(per_ask), ends_at_(ends_at) {}
  hal::SendStatus send(const hal::CanFrame& f) noexcept override {
    if (f.id != host::id::kCaptureControl ||
        f.data[0] != static_cast<std::uint8_t>(host::CaptureOp::kStop))
      return hal::SendStatus::kOk;
    count = std::min(count + per_ask_, ends_at_);
    ++asks;
    hal::CanFrame r = host::make_frame(*host::find_message(host::id::kReply));
    host::write_raw(r, host::signal(host::id::kReply, "command_id"), f.id);
    host::write_raw(r, host::signal(host::id::kReply, "seq"),
                    host::read_raw(f, host::signal(host::id::kCaptureControl, "seq")));
    host::write_raw(r, host::signal(host::id::kReply, "result"),
                    static_cast<std::uint32_t>(host::RefusalReason::kAccepted));
    host::write_raw(r, host::signal(host::id::kReply, "detail"), static_cast<std::uint32_t>(count));
    replies.push_back(r);
    return hal::SendStatus::kOk;
  }
  std::size_t count = 0;
  int asks = 0;

 private:
  std::size_t per_ask_, ends_at_;
};

// 1500 cycles that arrive 100 a poll: the wait asks until all are there (15 asks), not once.
TEST(CaptureClient, WaitTakesARecordThatCompletesLaterThanTheWallClockSays) {
  auto owned = std::make_unique<LaggingRecordBus>(100, 1500);
  LaggingRecordBus& bus = *owned;
  HostClient c(std::move(owned), "test:lagging-record", 0.2);
  EXPECT_EQ(wait_captured(c, 1500), 1500u);
  EXPECT_EQ(bus.asks, 15);
}

// A record that stopped at 1493 of 1500 (the controller stopped recording): the wait gives up
// after ten asks without growth and returns the short count, for the caller's failure to name.
TEST(CaptureClient, WaitReturnsTheShortCountOfARecordThatStoppedGrowing) {
  auto owned = std::make_unique<LaggingRecordBus>(500, 1493);
  LaggingRecordBus& bus = *owned;
  HostClient c(std::move(owned), "test:lagging-record", 0.2);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(wait_captured(c, 1500), 1493u);
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(bus.asks, 3 + 10);  // 500, 1000, 1493, then ten asks without growth
  EXPECT_GE(waited, 0.2);       // ten polls of 20 ms
}

}  // namespace
}  // namespace hip::tools
