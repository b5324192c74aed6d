// tests/hal/test_udp_bus.cpp: the UDP multicast software bus: loopback-only socket options as
// the kernel reports them, delivery between two buses without own echo, filters, deadlines
// (ppoll, no busy loop), malformed datagrams skipped, kernel timestamps, and the bus strings.
// Runs inside its own network namespace (run_in_netns.sh) where that is possible.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include "hal/linux/monotonic_clock.hpp"
#include "hal/linux/udp_bus.hpp"
#include "hal/open_bus.hpp"

namespace hip::hal {
namespace {

constexpr std::uint16_t kPort = 43121;  // not the default: tests may share a namespace

CanFrame make(std::uint32_t id, std::uint8_t len, bool ext = false) {
  CanFrame f;
  f.id = id;
  f.extended = ext;
  f.len = len;
  for (std::uint8_t i = 0; i < len; ++i) f.data[i] = static_cast<std::uint8_t>(0xA0 + i);
  return f;
}

std::unique_ptr<CanBus> open_or_die(std::string_view spec) {
  auto r = open_bus(spec);
  EXPECT_TRUE(r) << r.error;
  return std::move(r.bus);
}

TEST(HalUdpBus, SocketsAreLoopbackOnlyWithTtlZero) {
  auto r = open_udp_bus("239.74.163.2", kPort);
  ASSERT_TRUE(r) << r.error;
  auto& bus = dynamic_cast<UdpBus&>(*r.bus);
  const UdpSocketOptions o = bus.socket_options();
  EXPECT_EQ(o.tx_ttl, 0);
  EXPECT_EQ(o.tx_loop, 1);
  EXPECT_EQ(o.tx_interface_addr, "127.0.0.1");
  EXPECT_EQ(o.tx_bound_addr, "127.0.0.1");
  EXPECT_EQ(o.rx_bound_addr, "239.74.163.2:" + std::to_string(kPort));
  EXPECT_EQ(bus.name(), "udp:239.74.163.2:" + std::to_string(kPort));
}

TEST(HalUdpBus, DeliversBothWaysWithoutOwnEcho) {
  auto a = open_or_die("udp:239.74.163.2:43121");
  auto b = open_or_die("udp:239.74.163.2:43121");
  ASSERT_TRUE(a && b);
  const Nanos before = monotonic_clock().now();
  ASSERT_EQ(a->send(make(0x181, 8)), SendStatus::kOk);
  CanFrame f;
  ASSERT_EQ(b->receive(f, monotonic_clock().now() + 1'000'000'000).status, RecvStatus::kFrame);
  EXPECT_EQ(f.id, 0x181u);
  EXPECT_EQ(f.len, 8);
  EXPECT_EQ(f.data[7], 0xA7);
  EXPECT_GE(f.timestamp, before - 1'000'000);  // kernel stamp in the monotonic domain
  EXPECT_LE(f.timestamp, monotonic_clock().now() + 1'000'000);
  // a does not hear itself
  EXPECT_EQ(a->receive(f, monotonic_clock().now() + 50'000'000).status, RecvStatus::kTimeout);
  ASSERT_EQ(b->send(make(0x1ABCDEF, 0, true)), SendStatus::kOk);
  ASSERT_EQ(a->receive(f, monotonic_clock().now() + 1'000'000'000).status, RecvStatus::kFrame);
  EXPECT_TRUE(f.extended);
  EXPECT_EQ(f.id, 0x1ABCDEFu);
  EXPECT_EQ(dynamic_cast<UdpBus&>(*a).counters().rx_own, 1u);
}

TEST(HalUdpBus, FiltersAndInvalidFrames) {
  auto a = open_or_die("udp:239.74.163.2:43121");
  auto b = open_or_die("udp:239.74.163.2:43121");
  const CanFilter only_sync[] = {{.id = 0x080, .mask = kStdIdMask}};
  ASSERT_TRUE(b->set_filters(only_sync));
  a->send(make(0x181, 2));
  a->send(make(0x080, 0));
  CanFrame f;
  ASSERT_EQ(b->receive(f, monotonic_clock().now() + 1'000'000'000).status, RecvStatus::kFrame);
  EXPECT_EQ(f.id, 0x080u);
  EXPECT_EQ(dynamic_cast<UdpBus&>(*b).counters().rx_filtered, 1u);
  EXPECT_EQ(a->send(make(0x800, 0)), SendStatus::kInvalidFrame);
}

TEST(HalUdpBus, DeadlineIsKeptWithoutBusyWaiting) {
  auto a = open_or_die("udp:239.74.163.2:43121");
  CanFrame f;
  rusage r0{}, r1{};
  getrusage(RUSAGE_THREAD, &r0);
  const Nanos t0 = monotonic_clock().now();
  EXPECT_EQ(a->receive(f, t0 + 100'000'000).status, RecvStatus::kTimeout);
  const Nanos waited = monotonic_clock().now() - t0;
  getrusage(RUSAGE_THREAD, &r1);
  EXPECT_GE(waited, 100'000'000);
  const long cpu_us = (r1.ru_utime.tv_sec - r0.ru_utime.tv_sec) * 1'000'000 +
                      (r1.ru_utime.tv_usec - r0.ru_utime.tv_usec) +
                      (r1.ru_stime.tv_sec - r0.ru_stime.tv_sec) * 1'000'000 +
                      (r1.ru_stime.tv_usec - r0.ru_stime.tv_usec);
  EXPECT_LT(cpu_us, 50'000);  // asleep in ppoll, not spinning
  // a past deadline polls
  const Nanos t1 = monotonic_clock().now();
  EXPECT_EQ(a->receive(f, 0).status, RecvStatus::kTimeout);
  EXPECT_LT(monotonic_clock().now() - t1, 50'000'000);
}

TEST(HalUdpBus, SkipsDatagramsThatAreNotFrames) {
  auto b = open_or_die("udp:239.74.163.2:43121");
  const int s = socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(s, 0);
  const unsigned char ttl = 0;
  setsockopt(s, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl);
  in_addr lo{};
  lo.s_addr = htonl(INADDR_LOOPBACK);
  setsockopt(s, IPPROTO_IP, IP_MULTICAST_IF, &lo, sizeof lo);
  sockaddr_in dst{};
  dst.sin_family = AF_INET;
  dst.sin_port = htons(kPort);
  inet_pton(AF_INET, "239.74.163.2", &dst.sin_addr);
  const char junk[] = "not msgpack at all";
  const unsigned char no_id[] = {0x81, 0xA3, 'd', 'l', 'c', 0x00};  // {"dlc": 0}
  sendto(s, junk, sizeof junk, 0, reinterpret_cast<sockaddr*>(&dst), sizeof dst);
  sendto(s, no_id, sizeof no_id, 0, reinterpret_cast<sockaddr*>(&dst), sizeof dst);
  close(s);
  CanFrame f;
  EXPECT_EQ(b->receive(f, monotonic_clock().now() + 200'000'000).status, RecvStatus::kTimeout);
  EXPECT_EQ(dynamic_cast<UdpBus&>(*b).counters().rx_malformed, 2u);
}

TEST(HalOpenBus, MalformedStringsGiveOneClearLine) {
  struct Case {
    const char* spec;
    const char* says;
  };
  for (const Case& c : {Case{"", "empty bus string"}, Case{"can0", "unknown bus kind 'can0'"},
                        Case{"serial:/dev/tty", "unknown bus kind 'serial'"},
                        Case{"socketcan:", "missing the interface name"},
                        Case{"socketcan:nosuchcan7", "nosuchcan7"},
                        Case{"socketcan:averyveryverylongname", "longer than 15"},
                        Case{"udp:239.1.1.1", "expected udp:GROUP:PORT"},
                        Case{"udp:239.1.1.1:", "expected udp:GROUP:PORT"},
                        Case{"udp:239.1.1.1:99999", "not a number in 1..65535"},
                        Case{"udp:239.1.1.1:12x", "not a number"},
                        Case{"udp:10.0.0.1:43113", "not a multicast address"},
                        Case{"udp:ff15::1:43113", "not an IPv4 address"},
                        Case{"virtual:", "missing the bus name"}}) {
    const auto r = open_bus(c.spec);
    EXPECT_FALSE(r) << c.spec;
    EXPECT_NE(r.error.find(c.says), std::string::npos) << c.spec << " -> " << r.error;
    EXPECT_EQ(r.error.find('\n'), std::string::npos);
  }
}

TEST(HalOpenBus, OpensEachKind) {
  auto u = open_bus("udp");
  ASSERT_TRUE(u) << u.error;
  EXPECT_EQ(u.bus->name(), "udp:239.74.163.2:43113");
  auto v1 = open_bus("virtual:open_bus_test");
  auto v2 = open_bus("virtual:open_bus_test");
  ASSERT_TRUE(v1 && v2);
  CanFrame f = make(0x42, 1);
  ASSERT_EQ(v1.bus->send(f), SendStatus::kOk);
  ASSERT_EQ(v2.bus->receive(f, monotonic_clock().now() + 1'000'000'000).status, RecvStatus::kFrame);
  EXPECT_EQ(f.id, 0x42u);
  EXPECT_EQ(log_channel_name("socketcan:vcan0"), "vcan0");
  EXPECT_EQ(log_channel_name("virtual:x"), "x");
  EXPECT_EQ(log_channel_name("udp:239.74.163.2:43113"), "udp");
}

}  // namespace
}  // namespace hip::hal
