// tests/hal/test_no_alloc.cpp: the per-frame paths allocate nothing. Replaces the global
// operator new in this test binary to count allocations while frames flow (after warm-up):
// virtual bus send/receive with filters, bit-time model and faults; the python-can codec.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "hal/linux/python_can_codec.hpp"
#include "hal/virtual/virtual_bus.hpp"
#include "tests/common/allocation_counter.hpp"

namespace {
std::atomic<bool>& g_counting = hip::test::allocation_counting;
std::atomic<long>& g_allocations = hip::test::allocation_count;
}  // namespace

namespace hip::hal {
namespace {

struct Counting {
  Counting() {
    g_allocations = 0;
    g_counting = true;
  }
  ~Counting() { g_counting = false; }
  long count() const { return g_allocations; }
};

TEST(HalNoAlloc, VirtualBusFramePath) {
  ManualClock clock;
  VirtualBus bus(clock, {.max_endpoints = 4, .bitrate = 1'000'000});
  FaultRules faults;
  faults.add({.match = {.id = 0x181, .mask = kStdIdMask},
              .decision = {.action = FaultAction::kDelay, .delay = 1000},
              .period = 3});
  faults.add({.match = {.id = 0x182, .mask = kStdIdMask},
              .decision = {.action = FaultAction::kCorrupt, .xor_mask = {1}}});
  bus.set_fault_injector(&faults);
  auto* a = bus.open_endpoint();
  auto* b = bus.open_endpoint();
  auto* c = bus.open_endpoint();
  const CanFilter f1[] = {{.id = 0x180, .mask = 0x780}};
  c->set_filters(f1);
  CanFrame f;
  f.len = 8;
  long received = 0;
  {
    Counting counting;
    for (int k = 0; k < 10'000; ++k) {
      f.id = 0x180 + static_cast<std::uint32_t>(k % 4);
      a->send(f);
      clock.advance(200'000);
      CanFrame out;
      while (b->receive(out, clock.now()).status == RecvStatus::kFrame) ++received;
      while (c->receive(out, clock.now()).status == RecvStatus::kFrame) ++received;
      if (k % 1000 == 0) b->inject_state(BusState::kErrorPassive, 128, 0);
      RecvResult r = b->receive(out, clock.now());
      (void)r;
    }
    EXPECT_EQ(counting.count(), 0);
  }
  EXPECT_GT(received, 15'000);
}

TEST(HalNoAlloc, PythonCanCodec) {
  CanFrame f;
  f.id = 0x1ABCDE;
  f.extended = true;
  f.len = 8;
  std::array<std::uint8_t, kPythonCanMaxDatagram> buf;
  PythonCanMessage m;
  const std::size_t warm = encode_python_can(f, 1.5, buf);
  ASSERT_EQ(decode_python_can(std::span<const std::uint8_t>(buf.data(), warm), m),
            DecodeStatus::kOk);
  Counting counting;
  for (int k = 0; k < 1000; ++k) {
    f.len = static_cast<std::uint8_t>(k % 9);
    f.rtr = k % 7 == 0;
    const std::size_t n = encode_python_can(f, 1700000000.0 + k, buf);
    ASSERT_GT(n, 0u);
    ASSERT_EQ(decode_python_can(std::span<const std::uint8_t>(buf.data(), n), m),
              DecodeStatus::kOk);
    ASSERT_EQ(m.frame.len, f.len);
  }
  EXPECT_EQ(counting.count(), 0);
}

}  // namespace
}  // namespace hip::hal
