// tests/hal/test_virtual_bus.cpp: the in-process bus: delivery order and fan-out, no own echo,
// filters, the bit-time model (55 + 10n bits, frames serialised), tx queue limit, lockstep
// receive semantics, fault injection, bus-off, overflow, counters, and the named registry.
#include <gtest/gtest.h>

#include <thread>

#include "hal/can_bit_time.hpp"
#include "hal/virtual/virtual_bus.hpp"
#include "hal/virtual/virtual_registry.hpp"

namespace hip::hal {
namespace {

CanFrame make(std::uint32_t id, std::initializer_list<std::uint8_t> bytes, bool ext = false) {
  CanFrame f;
  f.id = id;
  f.extended = ext;
  f.len = static_cast<std::uint8_t>(bytes.size());
  std::copy(bytes.begin(), bytes.end(), f.data.begin());
  return f;
}

TEST(HalVirtualBus, BitLengthsMatchDavisWorstCase) {
  for (std::uint32_t n = 0; n <= 8; ++n) {
    EXPECT_EQ(can_frame_bits(false, n), 55u + 10u * n) << n;
    EXPECT_EQ(can_frame_bits(false, n, StuffingModel::kNominal), 47u + 8u * n) << n;
  }
  EXPECT_EQ(can_frame_bits(true, 0), 80u);   // 54 + 13 + floor(53/4)
  EXPECT_EQ(can_frame_bits(true, 8), 160u);  // 118 + 13 + floor(117/4)
  CanFrame rtr = make(0x123, {});
  rtr.rtr = true;
  rtr.len = 8;  // DLC 8, but no data field on the wire
  EXPECT_EQ(can_frame_bits(rtr), 55u);
  EXPECT_EQ(can_bits_duration(135, 1'000'000), 135'000);
  EXPECT_EQ(can_bits_duration(1, 3), 333'333'334);  // rounded up
}

TEST(HalVirtualBus, DeliversToEveryOtherEndpointInTransmitOrder) {
  ManualClock clock;
  VirtualBus bus(clock, {.max_endpoints = 3});
  auto* a = bus.open_endpoint();
  auto* b = bus.open_endpoint();
  auto* c = bus.open_endpoint();
  ASSERT_TRUE(a && b && c);
  ASSERT_EQ(bus.open_endpoint(), nullptr);
  EXPECT_EQ(a->send(make(0x100, {1})), SendStatus::kOk);
  EXPECT_EQ(b->send(make(0x080, {})), SendStatus::kOk);
  EXPECT_EQ(a->send(make(0x200, {2, 3})), SendStatus::kOk);
  CanFrame f;
  // c sees all three in send order (not in id order: arbitration is not modelled)
  for (std::uint32_t id : {0x100u, 0x080u, 0x200u}) {
    ASSERT_EQ(c->receive(f, 0).status, RecvStatus::kFrame);
    EXPECT_EQ(f.id, id);
  }
  EXPECT_EQ(c->receive(f, 0).status, RecvStatus::kTimeout);
  // a does not get its own frames back
  ASSERT_EQ(a->receive(f, 0).status, RecvStatus::kFrame);
  EXPECT_EQ(f.id, 0x080u);
  EXPECT_EQ(a->receive(f, 0).status, RecvStatus::kTimeout);
  ASSERT_EQ(b->receive(f, 0).status, RecvStatus::kFrame);
  EXPECT_EQ(f.id, 0x100u);
  ASSERT_EQ(b->receive(f, 0).status, RecvStatus::kFrame);
  EXPECT_EQ(f.id, 0x200u);
  EXPECT_EQ(f.len, 2);
  EXPECT_EQ(f.data[0], 2);
  EXPECT_EQ(f.data[1], 3);
  EXPECT_EQ(bus.counters().tx_frames, 3u);
  EXPECT_EQ(bus.counters().rx_frames, 6u);
  EXPECT_EQ(a->counters().tx_frames, 2u);
  EXPECT_EQ(c->counters().rx_frames, 3u);
}

TEST(HalVirtualBus, ReceiveOwnAndWireCopy) {
  ManualClock clock;
  VirtualBus bus(clock, {.max_endpoints = 2, .receive_own = true});
  auto* a = bus.open_endpoint();
  CanFrame rtr = make(0x7FF, {9, 9, 9});
  rtr.rtr = true;
  ASSERT_EQ(a->send(rtr), SendStatus::kOk);
  CanFrame f;
  ASSERT_EQ(a->receive(f, 0).status, RecvStatus::kFrame);
  EXPECT_TRUE(f.rtr);
  EXPECT_EQ(f.len, 3);
  EXPECT_EQ(f.data, (std::array<std::uint8_t, 8>{}));  // an RTR frame carries no data
}

TEST(HalVirtualBus, RejectsInvalidFrames) {
  ManualClock clock;
  VirtualBus bus(clock);
  auto* a = bus.open_endpoint();
  EXPECT_EQ(a->send(make(0x800, {})), SendStatus::kInvalidFrame);
  EXPECT_EQ(a->send(make(0x20000000, {}, true)), SendStatus::kInvalidFrame);
  CanFrame f = make(1, {});
  f.len = 9;
  EXPECT_EQ(a->send(f), SendStatus::kInvalidFrame);
  EXPECT_EQ(bus.counters().tx_rejected, 3u);
  EXPECT_EQ(bus.counters().tx_frames, 0u);
}

TEST(HalVirtualBus, FiltersSelectByIdMaskAndKind) {
  ManualClock clock;
  VirtualBus bus(clock);
  auto* tx = bus.open_endpoint();
  auto* rx = bus.open_endpoint();
  const CanFilter filters[] = {{.id = 0x180, .mask = 0x780},  // TPDO1 of any node, standard only
                               {.id = 0x1234, .mask = kExtIdMask, .extended = true}};
  ASSERT_TRUE(rx->set_filters(filters));
  tx->send(make(0x181, {}));
  tx->send(make(0x201, {}));
  tx->send(make(0x181, {}, true));
  tx->send(make(0x1234, {}, true));
  tx->send(make(0x1FF, {}));
  CanFrame f;
  ASSERT_EQ(rx->receive(f, 0).status, RecvStatus::kFrame);
  EXPECT_EQ(f.id, 0x181u);
  EXPECT_FALSE(f.extended);
  ASSERT_EQ(rx->receive(f, 0).status, RecvStatus::kFrame);
  EXPECT_EQ(f.id, 0x1234u);
  ASSERT_EQ(rx->receive(f, 0).status, RecvStatus::kFrame);
  EXPECT_EQ(f.id, 0x1FFu);
  EXPECT_EQ(rx->receive(f, 0).status, RecvStatus::kTimeout);
  EXPECT_EQ(rx->counters().rx_filtered, 2u);
  std::array<CanFilter, kMaxFilters + 1> too_many{};
  EXPECT_FALSE(rx->set_filters(too_many));
  ASSERT_TRUE(rx->set_filters({}));  // empty: everything passes again
  tx->send(make(0x201, {}));
  EXPECT_EQ(rx->receive(f, 0).status, RecvStatus::kFrame);
}

TEST(HalVirtualBus, BitTimeModelSerialisesFramesOnTheMedium) {
  ManualClock clock(1'000);
  VirtualBus bus(clock, {.bitrate = 1'000'000});
  auto* a = bus.open_endpoint();
  auto* b = bus.open_endpoint();
  auto* c = bus.open_endpoint();
  ASSERT_EQ(a->send(make(0x080, {})), SendStatus::kOk);                        // 55 us
  ASSERT_EQ(b->send(make(0x181, {1, 2, 3, 4, 5, 6, 7, 8})), SendStatus::kOk);  // +135 us
  CanFrame f;
  // lockstep: nothing has arrived yet, whatever the deadline
  EXPECT_EQ(c->receive(f, 1'000'000'000).status, RecvStatus::kTimeout);
  clock.set(1'000 + 54'999);
  EXPECT_EQ(c->receive(f, 0).status, RecvStatus::kTimeout);
  clock.set(1'000 + 55'000);
  ASSERT_EQ(c->receive(f, 0).status, RecvStatus::kFrame);
  EXPECT_EQ(f.timestamp, 56'000);
  EXPECT_EQ(c->receive(f, 0).status, RecvStatus::kTimeout);
  EXPECT_EQ(bus.medium_busy_until(), 1'000 + 190'000);
  clock.set(1'000 + 190'000);
  ASSERT_EQ(c->receive(f, 0).status, RecvStatus::kFrame);
  EXPECT_EQ(f.id, 0x181u);
  EXPECT_EQ(f.timestamp, 191'000);
  EXPECT_EQ(bus.counters().bits, 190u);
  // an idle medium starts the next frame at once
  clock.set(500'000);
  a->send(make(0x080, {}));
  EXPECT_EQ(bus.medium_busy_until(), 555'000);
}

TEST(HalVirtualBus, TxQueueFullWhileFramesWaitForTheMedium) {
  ManualClock clock;
  VirtualBus bus(clock, {.tx_queue_frames = 3, .bitrate = 1'000'000});
  auto* a = bus.open_endpoint();
  auto* b = bus.open_endpoint();
  for (int i = 0; i < 3; ++i) EXPECT_EQ(a->send(make(0x100, {})), SendStatus::kOk);
  EXPECT_EQ(a->send(make(0x100, {})), SendStatus::kQueueFull);
  EXPECT_EQ(b->send(make(0x101, {})), SendStatus::kOk);  // another node has its own mailboxes
  clock.set(55'000);                                     // the first frame has left
  EXPECT_EQ(a->send(make(0x100, {})), SendStatus::kOk);
  EXPECT_EQ(a->counters().tx_rejected, 1u);
}

TEST(HalVirtualBus, ReceiveQueueOverflowLosesNewFrames) {
  ManualClock clock;
  VirtualBus bus(clock, {.rx_queue_frames = 2});
  auto* a = bus.open_endpoint();
  auto* b = bus.open_endpoint();
  for (std::uint32_t id = 1; id <= 4; ++id) a->send(make(id, {}));
  CanFrame f;
  ASSERT_EQ(b->receive(f, 0).status, RecvStatus::kFrame);
  EXPECT_EQ(f.id, 1u);
  ASSERT_EQ(b->receive(f, 0).status, RecvStatus::kFrame);
  EXPECT_EQ(f.id, 2u);
  EXPECT_EQ(b->receive(f, 0).status, RecvStatus::kTimeout);
  EXPECT_EQ(b->counters().rx_overflow, 2u);
}

TEST(HalVirtualBus, FaultRulesDropDelayCorrupt) {
  ManualClock clock;
  VirtualBus bus(clock);
  FaultRules faults;
  // drop the 2nd and 3rd SYNC
  ASSERT_TRUE(faults.add({.match = {.id = 0x080, .mask = kStdIdMask},
                          .decision = {.action = FaultAction::kDrop},
                          .after = 1,
                          .count = 2}));
  // delay every TPDO1 of node 1 by 300 us
  ASSERT_TRUE(faults.add({.match = {.id = 0x181, .mask = kStdIdMask},
                          .decision = {.action = FaultAction::kDelay, .delay = 300'000}}));
  // flip bit 0 of byte 0 and all of byte 1 of RPDO1 frames
  ASSERT_TRUE(
      faults.add({.match = {.id = 0x201, .mask = kStdIdMask},
                  .decision = {.action = FaultAction::kCorrupt, .xor_mask = {0x01, 0xFF}}}));
  EXPECT_FALSE(faults.add({.period = 0}));
  bus.set_fault_injector(&faults);
  auto* a = bus.open_endpoint();
  auto* b = bus.open_endpoint();
  for (int i = 0; i < 4; ++i) a->send(make(0x080, {}));
  a->send(make(0x181, {7}));
  a->send(make(0x201, {0x10, 0x20, 0x30}));
  CanFrame f;
  std::vector<std::uint32_t> got;
  while (b->receive(f, 0).status == RecvStatus::kFrame) {
    got.push_back(f.id);
    if (f.id == 0x201) {
      EXPECT_EQ(f.data[0], 0x11);
      EXPECT_EQ(f.data[1], 0xDF);
      EXPECT_EQ(f.data[2], 0x30);
    }
  }
  EXPECT_EQ(got, (std::vector<std::uint32_t>{0x080, 0x080, 0x201}));
  clock.advance(299'999);
  EXPECT_EQ(b->receive(f, 0).status, RecvStatus::kTimeout);
  clock.advance(1);
  ASSERT_EQ(b->receive(f, 0).status, RecvStatus::kFrame);
  EXPECT_EQ(f.id, 0x181u);
  EXPECT_EQ(f.timestamp, 300'000);
  EXPECT_EQ(bus.counters().fault_dropped, 2u);
  EXPECT_EQ(bus.counters().fault_delayed, 1u);
  EXPECT_EQ(bus.counters().fault_corrupted, 1u);
  EXPECT_EQ(faults.applied(0), 2u);
}

TEST(HalVirtualBus, DelayedFrameIsOvertakenByLaterOnes) {
  ManualClock clock;
  VirtualBus bus(clock, {.bitrate = 1'000'000});
  FaultRules faults;
  faults.add({.match = {.id = 0x100, .mask = kStdIdMask},
              .decision = {.action = FaultAction::kDelay, .delay = 100'000}});
  bus.set_fault_injector(&faults);
  auto* a = bus.open_endpoint();
  auto* b = bus.open_endpoint();
  a->send(make(0x100, {}));  // arrives 55 + 100 us
  a->send(make(0x101, {}));  // arrives 110 us
  clock.set(1'000'000);
  CanFrame f;
  ASSERT_EQ(b->receive(f, 0).status, RecvStatus::kFrame);
  EXPECT_EQ(f.id, 0x101u);
  ASSERT_EQ(b->receive(f, 0).status, RecvStatus::kFrame);
  EXPECT_EQ(f.id, 0x100u);
  EXPECT_EQ(f.timestamp, 155'000);
}

TEST(HalVirtualBus, BusOffNodeNeitherSendsNorReceivesUntilRecovered) {
  ManualClock clock;
  VirtualBus bus(clock);
  auto* a = bus.open_endpoint();
  auto* b = bus.open_endpoint();
  a->send(make(0x1, {}));  // pending in b, lost when b goes bus-off
  b->inject_state(BusState::kBusOff, 255, 0);
  EXPECT_EQ(b->state(), BusState::kBusOff);
  CanFrame f;
  RecvResult r = b->receive(f, 0);
  ASSERT_EQ(r.status, RecvStatus::kError);
  EXPECT_EQ(r.error.state, BusState::kBusOff);
  EXPECT_EQ(r.error.tx_errors, 255);
  EXPECT_EQ(b->send(make(0x2, {})), SendStatus::kBusOff);
  a->send(make(0x3, {}));
  EXPECT_EQ(b->receive(f, 0).status, RecvStatus::kTimeout);
  EXPECT_EQ(b->counters().rx_missed_bus_off, 1u);
  b->inject_state(BusState::kErrorActive);
  r = b->receive(f, 0);
  ASSERT_EQ(r.status, RecvStatus::kError);
  EXPECT_EQ(r.error.state, BusState::kErrorActive);
  EXPECT_EQ(b->send(make(0x2, {})), SendStatus::kOk);
  b->inject_state(BusState::kDown);
  EXPECT_EQ(b->receive(f, 0).status, RecvStatus::kDown);
  EXPECT_EQ(b->send(make(0x2, {})), SendStatus::kDown);
}

TEST(HalVirtualBus, ErrorPassiveStillWorksAndIsReportedInOrder) {
  ManualClock clock;
  VirtualBus bus(clock);
  auto* a = bus.open_endpoint();
  auto* b = bus.open_endpoint();
  a->send(make(0x1, {}));
  b->inject_state(BusState::kErrorPassive, 128, 3);
  a->send(make(0x2, {}));
  CanFrame f;
  EXPECT_EQ(b->receive(f, 0).status, RecvStatus::kFrame);
  RecvResult r = b->receive(f, 0);
  ASSERT_EQ(r.status, RecvStatus::kError);
  EXPECT_EQ(r.error.state, BusState::kErrorPassive);
  ASSERT_EQ(b->receive(f, 0).status, RecvStatus::kFrame);
  EXPECT_EQ(f.id, 2u);
}

TEST(HalVirtualBus, ClosedEndpointIsReusedClean) {
  ManualClock clock;
  VirtualBus bus(clock, {.max_endpoints = 2});
  auto* a = bus.open_endpoint();
  auto* b = bus.open_endpoint();
  a->send(make(0x5, {}));
  bus.close_endpoint(*b);
  EXPECT_EQ(bus.open_count(), 1u);
  a->send(make(0x6, {}));
  auto* b2 = bus.open_endpoint();
  ASSERT_EQ(b2, b);
  CanFrame f;
  EXPECT_EQ(b2->receive(f, 0).status, RecvStatus::kTimeout);
  EXPECT_EQ(b2->counters().rx_frames, 0u);
}

TEST(HalVirtualBus, DeterministicTranscript) {
  auto run = [] {
    ManualClock clock;
    VirtualBus bus(clock, {.bitrate = 500'000});
    FaultRules faults;
    faults.add({.match = {.mask = 0, .match_ext = false},
                .decision = {.action = FaultAction::kDrop},
                .after = 3,
                .period = 7});
    bus.set_fault_injector(&faults);
    auto* a = bus.open_endpoint();
    auto* b = bus.open_endpoint();
    std::vector<std::pair<std::uint32_t, Nanos>> log;
    CanFrame f;
    for (int k = 0; k < 200; ++k) {
      a->send(make(0x100 + static_cast<std::uint32_t>(k % 9), {static_cast<std::uint8_t>(k)}));
      if (k % 3 == 0)
        b->send(make(0x580 + static_cast<std::uint32_t>(k % 5), {1, 2, 3, 4, 5, 6, 7, 8}));
      clock.advance(400'000 + (k % 4) * 10'000);
      while (b->receive(f, clock.now()).status == RecvStatus::kFrame)
        log.emplace_back(f.id, f.timestamp);
      while (a->receive(f, clock.now()).status == RecvStatus::kFrame)
        log.emplace_back(f.id, f.timestamp);
    }
    return log;
  };
  const auto first = run();
  EXPECT_GT(first.size(), 200u);
  EXPECT_EQ(first, run());
}

TEST(HalVirtualRegistry, NamedBusIsSharedWithinTheProcess) {
  ManualClock clock;
  auto a = open_virtual_bus("virtual:reg_test", clock, {.max_endpoints = 2});
  ASSERT_TRUE(a) << a.error;
  auto b = open_virtual_bus("reg_test", clock);
  ASSERT_TRUE(b) << b.error;
  EXPECT_EQ(a.bus->name(), "virtual:reg_test");
  auto c = open_virtual_bus("virtual:reg_test", clock);
  EXPECT_FALSE(c);
  EXPECT_NE(c.error.find("endpoints are in use"), std::string::npos) << c.error;
  ManualClock other;
  auto d = open_virtual_bus("virtual:reg_test", other);
  EXPECT_FALSE(d);
  EXPECT_NE(d.error.find("another clock"), std::string::npos) << d.error;
  EXPECT_FALSE(open_virtual_bus("virtual:", clock));
  ASSERT_EQ(a.bus->send(make(0x42, {1})), SendStatus::kOk);
  CanFrame f;
  ASSERT_EQ(b.bus->receive(f, 0).status, RecvStatus::kFrame);
  EXPECT_EQ(f.id, 0x42u);
  ASSERT_NE(virtual_bus_of(*a.bus), nullptr);
  EXPECT_EQ(virtual_bus_of(*a.bus), virtual_bus_of(*b.bus));
  EXPECT_EQ(virtual_bus_of(*a.bus)->counters().tx_frames, 1u);
  ASSERT_NE(virtual_endpoint_of(*b.bus), nullptr);
  // the bus dies with its last endpoint; the name can then be created afresh
  a.bus.reset();
  b.bus.reset();
  ManualClock fresh;
  auto e = open_virtual_bus("virtual:reg_test", fresh);
  EXPECT_TRUE(e) << e.error;
}

TEST(HalVirtualRegistry, RealtimeReceiveWaitsForAFrameOrTheDeadline) {
  auto a = open_virtual_bus_realtime("virtual:rt_test");
  auto b = open_virtual_bus_realtime("virtual:rt_test");
  ASSERT_TRUE(a && b);
  const Clock& clock = steady_clock();
  CanFrame f;
  const Nanos t0 = clock.now();
  EXPECT_EQ(b.bus->receive(f, t0 + 20'000'000).status, RecvStatus::kTimeout);
  EXPECT_GE(clock.now() - t0, 20'000'000);
  std::thread sender([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    a.bus->send(make(0x99, {}));
  });
  const Nanos t1 = clock.now();
  const RecvResult r = b.bus->receive(f, t1 + 5'000'000'000);
  sender.join();
  ASSERT_EQ(r.status, RecvStatus::kFrame);
  EXPECT_EQ(f.id, 0x99u);
  EXPECT_LT(clock.now() - t1, 4'000'000'000);  // woken by the send, not by the deadline
}

}  // namespace
}  // namespace hip::hal
