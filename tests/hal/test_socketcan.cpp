// tests/hal/test_socketcan.cpp: the SocketCAN backend on a real kernel's vcan0: send/receive of
// every frame shape, no own echo (and CAN_RAW_RECV_OWN_MSGS when asked), kernel filters,
// error frames decoded into bus states (bus-off blocks send), ppoll deadlines without busy
// waiting, kernel rx timestamps, kernel drop counts, interface down, and open errors.
// Runs in the QEMU VM (scripts/vcan-vm) and natively where vcan0 exists; skips otherwise.
#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>

#include "hal/linux/monotonic_clock.hpp"
#include "hal/linux/socketcan_bus.hpp"
#include "hal/open_bus.hpp"

namespace hip::hal {
namespace {

std::string ifname() {
  const char* e = std::getenv("HIP_VCAN_IF");
  return e ? e : "vcan0";
}

Nanos in_ms(int ms) { return monotonic_clock().now() + Nanos{ms} * 1'000'000; }

class HalSocketCan : public ::testing::Test {
 protected:
  void SetUp() override {
    if (if_nametoindex(ifname().c_str()) == 0) GTEST_SKIP() << "no interface " << ifname();
    set_up(true);
    a_ = open("a");
    b_ = open("b");
  }
  void TearDown() override {
    if (if_nametoindex(ifname().c_str()) != 0) set_up(true);
  }
  std::unique_ptr<CanBus> open(const char* who, SocketCanOptions o = {}) {
    auto r = open_socketcan(ifname(), o);
    EXPECT_TRUE(r) << who << ": " << r.error;
    return std::move(r.bus);
  }
  // Brings the interface up or down (needs CAP_NET_ADMIN); false if not permitted.
  static bool set_up(bool up) {
    const int s = socket(AF_INET, SOCK_DGRAM, 0);
    ifreq ifr{};
    std::strncpy(ifr.ifr_name, ifname().c_str(), IFNAMSIZ - 1);
    bool ok = ioctl(s, SIOCGIFFLAGS, &ifr) == 0;
    if (ok) {
      if (up)
        ifr.ifr_flags |= IFF_UP;
      else
        ifr.ifr_flags &= ~IFF_UP;
      ok = ioctl(s, SIOCSIFFLAGS, &ifr) == 0;
    }
    close(s);
    return ok;
  }
  // Writes a raw kernel frame (e.g. an error frame, as a controller driver would report it).
  static void inject_raw(canid_t id, std::array<std::uint8_t, 8> data) {
    const int s = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = static_cast<int>(if_nametoindex(ifname().c_str()));
    ASSERT_EQ(bind(s, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
    can_frame f{};
    f.can_id = id;
    f.len = 8;
    std::memcpy(f.data, data.data(), 8);
    ASSERT_EQ(write(s, &f, sizeof f), static_cast<ssize_t>(sizeof f));
    close(s);
  }
  void drain(CanBus& bus) {
    CanFrame f;
    while (bus.receive(f, 0).status != RecvStatus::kTimeout) {
    }
  }
  std::unique_ptr<CanBus> a_, b_;
};

TEST_F(HalSocketCan, SendsAndReceivesEveryShapeWithKernelTimestamps) {
  for (bool ext : {false, true}) {
    for (bool rtr : {false, true}) {
      for (std::uint8_t len = 0; len <= 8; ++len) {
        CanFrame f;
        f.extended = ext;
        f.rtr = rtr;
        f.id = ext ? 0x1F334455u - len : 0x7FFu - len;
        f.len = len;
        if (!rtr) {
          for (std::uint8_t i = 0; i < len; ++i) f.data[i] = static_cast<std::uint8_t>(i * 31 + 7);
        }
        const Nanos before = monotonic_clock().now();
        ASSERT_EQ(a_->send(f), SendStatus::kOk);
        CanFrame got;
        ASSERT_EQ(b_->receive(got, in_ms(1000)).status, RecvStatus::kFrame);
        EXPECT_EQ(got.id, f.id);
        EXPECT_EQ(got.extended, ext);
        EXPECT_EQ(got.rtr, rtr);
        EXPECT_EQ(got.len, len);
        EXPECT_EQ(got.data, f.data);
        EXPECT_GE(got.timestamp, before - 2'000'000);
        EXPECT_LE(got.timestamp, monotonic_clock().now() + 2'000'000);
      }
    }
  }
  CanFrame f;
  EXPECT_EQ(a_->receive(f, 0).status, RecvStatus::kTimeout);  // no own echo by default
  EXPECT_EQ(b_->name(), "socketcan:" + ifname());
}

TEST_F(HalSocketCan, ReceiveOwnWhenAsked) {
  auto own = open("own", {.receive_own = true});
  CanFrame f;
  f.id = 0x321;
  ASSERT_EQ(own->send(f), SendStatus::kOk);
  CanFrame got;
  ASSERT_EQ(own->receive(got, in_ms(1000)).status, RecvStatus::kFrame);
  EXPECT_EQ(got.id, 0x321u);
  drain(*b_);
}

TEST_F(HalSocketCan, KernelFiltersByIdMaskAndKind) {
  const CanFilter filters[] = {{.id = 0x180, .mask = 0x780},
                               {.id = 0x00ABCDEF, .mask = kExtIdMask, .extended = true}};
  ASSERT_TRUE(b_->set_filters(filters));
  auto send = [&](std::uint32_t id, bool ext) {
    CanFrame f;
    f.id = id;
    f.extended = ext;
    ASSERT_EQ(a_->send(f), SendStatus::kOk);
  };
  send(0x181, false);
  send(0x181, true);   // same number, extended: rejected (match_ext)
  send(0x201, false);  // rejected
  send(0xABCDEF, true);
  send(0x1FF, false);
  CanFrame f;
  ASSERT_EQ(b_->receive(f, in_ms(500)).status, RecvStatus::kFrame);
  EXPECT_EQ(f.id, 0x181u);
  EXPECT_FALSE(f.extended);
  ASSERT_EQ(b_->receive(f, in_ms(500)).status, RecvStatus::kFrame);
  EXPECT_EQ(f.id, 0xABCDEFu);
  ASSERT_EQ(b_->receive(f, in_ms(500)).status, RecvStatus::kFrame);
  EXPECT_EQ(f.id, 0x1FFu);
  EXPECT_EQ(b_->receive(f, in_ms(50)).status, RecvStatus::kTimeout);
  std::array<CanFilter, kMaxFilters + 1> too_many{};
  EXPECT_FALSE(b_->set_filters(too_many));
  ASSERT_TRUE(b_->set_filters({}));  // empty: everything again (not nothing, as the kernel would)
  send(0x201, false);
  EXPECT_EQ(b_->receive(f, in_ms(500)).status, RecvStatus::kFrame);
}

TEST_F(HalSocketCan, ErrorFramesBecomeBusStates) {
  inject_raw(CAN_ERR_FLAG | CAN_ERR_CRTL | CAN_ERR_CNT,
             {0, CAN_ERR_CRTL_TX_PASSIVE, 0, 0, 0, 0, 130, 5});
  CanFrame f;
  RecvResult r = b_->receive(f, in_ms(1000));
  ASSERT_EQ(r.status, RecvStatus::kError);
  EXPECT_EQ(r.error.state, BusState::kErrorPassive);
  EXPECT_EQ(r.error.tx_errors, 130);
  EXPECT_EQ(r.error.rx_errors, 5);
  EXPECT_EQ(b_->state(), BusState::kErrorPassive);

  inject_raw(CAN_ERR_FLAG | CAN_ERR_BUSOFF, {});
  r = b_->receive(f, in_ms(1000));
  ASSERT_EQ(r.status, RecvStatus::kError);
  EXPECT_EQ(r.error.state, BusState::kBusOff);
  EXPECT_TRUE(r.error.error_class & CAN_ERR_BUSOFF);
  EXPECT_EQ(b_->state(), BusState::kBusOff);
  EXPECT_EQ(b_->send(CanFrame{}), SendStatus::kBusOff);

  inject_raw(CAN_ERR_FLAG | CAN_ERR_RESTARTED, {});
  r = b_->receive(f, in_ms(1000));
  ASSERT_EQ(r.status, RecvStatus::kError);
  EXPECT_EQ(r.error.state, BusState::kErrorActive);
  EXPECT_EQ(b_->send(CanFrame{}), SendStatus::kOk);

  auto quiet = open("quiet", {.error_frames = false});
  inject_raw(CAN_ERR_FLAG | CAN_ERR_BUSOFF, {});
  EXPECT_EQ(quiet->receive(f, in_ms(50)).status, RecvStatus::kTimeout);
  drain(*a_);
  drain(*b_);
}

TEST_F(HalSocketCan, DeadlinesWithoutBusyWaiting) {
  CanFrame f;
  rusage r0{}, r1{};
  getrusage(RUSAGE_THREAD, &r0);
  const Nanos t0 = monotonic_clock().now();
  EXPECT_EQ(b_->receive(f, t0 + 100'000'000).status, RecvStatus::kTimeout);
  const Nanos waited = monotonic_clock().now() - t0;
  getrusage(RUSAGE_THREAD, &r1);
  EXPECT_GE(waited, 100'000'000);
  EXPECT_LT(waited, 2'000'000'000);
  const long cpu_us = (r1.ru_utime.tv_sec - r0.ru_utime.tv_sec) * 1'000'000 +
                      (r1.ru_utime.tv_usec - r0.ru_utime.tv_usec) +
                      (r1.ru_stime.tv_sec - r0.ru_stime.tv_sec) * 1'000'000 +
                      (r1.ru_stime.tv_usec - r0.ru_stime.tv_usec);
  EXPECT_LT(cpu_us, 50'000);
  const Nanos t1 = monotonic_clock().now();
  EXPECT_EQ(b_->receive(f, 0).status, RecvStatus::kTimeout);  // past deadline: poll
  EXPECT_LT(monotonic_clock().now() - t1, 50'000'000);
}

TEST_F(HalSocketCan, KernelDropsAreCounted) {
  auto* rx = dynamic_cast<SocketCanBus*>(b_.get());
  ASSERT_NE(rx, nullptr);
  const int small = 1;  // the kernel rounds up to its minimum
  ASSERT_EQ(setsockopt(rx->fd(), SOL_SOCKET, SO_RCVBUF, &small, sizeof small), 0);
  CanFrame f;
  f.id = 0x100;
  f.len = 8;
  int sent = 0;
  for (int i = 0; i < 2000; ++i) sent += a_->send(f) == SendStatus::kOk;
  int got = 0;
  while (b_->receive(f, in_ms(20)).status == RecvStatus::kFrame) ++got;
  EXPECT_LT(got, sent);
  // the count arrives with the next frame after the drops
  a_->send(f);
  ASSERT_EQ(b_->receive(f, in_ms(500)).status, RecvStatus::kFrame);
  EXPECT_EQ(rx->counters().rx_dropped_kernel, static_cast<std::uint64_t>(sent - got));
}

TEST_F(HalSocketCan, InterfaceDownIsReported) {
  if (!set_up(false)) GTEST_SKIP() << "needs CAP_NET_ADMIN to bring " << ifname() << " down";
  EXPECT_EQ(a_->state(), BusState::kDown);
  CanFrame f;
  EXPECT_EQ(a_->send(f), SendStatus::kDown);
  EXPECT_EQ(b_->receive(f, in_ms(100)).status, RecvStatus::kDown);
  ASSERT_TRUE(set_up(true));
  EXPECT_EQ(a_->state(), BusState::kErrorActive);
  f.id = 0x55;
  ASSERT_EQ(a_->send(f), SendStatus::kOk);
  ASSERT_EQ(b_->receive(f, in_ms(1000)).status, RecvStatus::kFrame);
  EXPECT_EQ(f.id, 0x55u);
}

TEST(HalSocketCanOpen, MissingInterfacesAreOneClearLine) {
  auto r = open_bus("socketcan:nosuchcan3");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error.find("nosuchcan3"), std::string::npos) << r.error;
  r = open_bus("socketcan:lo");
  ASSERT_FALSE(r);
  // either "not a CAN interface" or no CAN in the kernel at all: both name the problem
  EXPECT_TRUE(r.error.find("not a CAN interface") != std::string::npos ||
              r.error.find("CAN socket") != std::string::npos)
      << r.error;
}

TEST(HalSocketCanDecode, ErrorFrameClasses) {
  std::array<std::uint8_t, 8> d{};
  d[1] = CAN_ERR_CRTL_RX_WARNING;
  EXPECT_EQ(decode_error_frame(CAN_ERR_CRTL, d, BusState::kErrorActive).state,
            BusState::kErrorWarning);
  d[1] = CAN_ERR_CRTL_ACTIVE;
  EXPECT_EQ(decode_error_frame(CAN_ERR_CRTL, d, BusState::kErrorPassive).state,
            BusState::kErrorActive);
  d[1] = 0;
  EXPECT_EQ(decode_error_frame(CAN_ERR_PROT, d, BusState::kErrorPassive).state,
            BusState::kErrorPassive);
  EXPECT_EQ(decode_error_frame(CAN_ERR_BUSOFF, d, BusState::kErrorPassive).state,
            BusState::kBusOff);
  EXPECT_EQ(decode_error_frame(CAN_ERR_RESTARTED, d, BusState::kBusOff).state,
            BusState::kErrorActive);
}

}  // namespace
}  // namespace hip::hal
