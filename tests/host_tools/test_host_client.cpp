// tests/host_tools/test_host_client.cpp: hipctl's request/reply client (host_client.hpp) against
// the controller's own frame gate (firmware/app/host_frame_check.hpp), on a bus that answers each
// frame at once as the host server does: the reply carries the frame's identifier and seq, and a
// refused repeat is answered RefusalReason::kDuplicate without being acted on.
#include <gtest/gtest.h>

#include <deque>
#include <memory>
#include <vector>

#include "firmware/app/host_frame_check.hpp"
#include "firmware/app/host_protocol.hpp"
#include "host_tools/hipctl/host_client.hpp"
#include "tests/host_tools/reply_queue_bus.hpp"

namespace hip::tools {
namespace {

namespace host = app::host;

// The controller's side in one object: every frame through the real gate, one reply each.
class GateAnsweringBus final : public test::ReplyQueueBus {
 public:
  GateAnsweringBus() : ReplyQueueBus("test:gate") {}
  hal::SendStatus send(const hal::CanFrame& f) noexcept override {
    const host::Admission a = gate.admit(f);
    sent.push_back(f);
    const host::Message* m = host::find_message(f.id);
    const host::Signal* s = m ? host::find_signal(*m, "seq") : nullptr;
    hal::CanFrame r{};
    r.id = host::id::kReply;
    r.len = host::find_message(host::id::kReply)->length;
    host::write_raw(r, host::signal(host::id::kReply, "command_id"), f.id);
    host::write_raw(r, host::signal(host::id::kReply, "seq"), s ? f.data[s->start_byte] : 0);
    const auto result = a == host::Admission::kAdmitted ? host::RefusalReason::kAccepted
                                                        : host::RefusalReason::kDuplicate;
    host::write_raw(r, host::signal(host::id::kReply, "result"),
                    static_cast<std::uint32_t>(result));
    replies.push_back(r);
    return hal::SendStatus::kOk;
  }

 protected:
  std::uint8_t last_admitted_seq() const noexcept override { return gate.last_seq(); }

 public:
  host::HostFrameGate gate;
  std::vector<hal::CanFrame> sent;
};

// The frame an earlier hipctl sent last on the command identifier, with seq `seq`, as the gate
// admitted it.
void admit_earlier_command(host::HostFrameGate& gate, std::uint8_t seq) {
  hal::CanFrame f = host::command_frame(host::Command::kDisable, seq, 0);
  host::seal(f);
  ASSERT_EQ(gate.admit(f), host::Admission::kAdmitted);
}

// A fresh hipctl whose first seq is, by chance, the seq of the earlier hipctl's last command: the
// gate refuses it as a repeat (nothing acted on), and the client sends it once more with the next
// seq, which is admitted.
TEST(HostClient, ASeqThatCollidesWithAnEarlierHipctlsIsSentAgainWithTheNext) {
  auto owned = std::make_unique<GateAnsweringBus>();
  GateAnsweringBus& bus = *owned;
  HostClient c(std::move(owned), "test:gate", 0.2);
  const std::uint8_t before = c.next_seq();  // the request below takes before + 1
  admit_earlier_command(bus.gate, static_cast<std::uint8_t>(before + 1));
  const HostReplyInfo r = c.command(host::Command::kEnable);
  EXPECT_TRUE(r.accepted()) << r.text();
  ASSERT_EQ(bus.sent.size(), 2u);  // the refused one and the one admitted
  EXPECT_EQ(bus.gate.counters().duplicate, 1u);
  EXPECT_EQ(bus.gate.last_seq(), static_cast<std::uint8_t>(before + 2));
}

// Without a collision a request is sent once.
TEST(HostClient, ARequestIsSentOnceWhenAdmitted) {
  auto owned = std::make_unique<GateAnsweringBus>();
  GateAnsweringBus& bus = *owned;
  HostClient c(std::move(owned), "test:gate", 0.2);
  const std::uint8_t before = c.next_seq();
  admit_earlier_command(bus.gate, before);  // the earlier hipctl's last seq: not ours
  EXPECT_TRUE(c.command(host::Command::kEnable).accepted());
  EXPECT_EQ(bus.sent.size(), 1u);
  EXPECT_EQ(bus.gate.counters().duplicate, 0u);
}

}  // namespace
}  // namespace hip::tools
