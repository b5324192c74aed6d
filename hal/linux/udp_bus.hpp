// hal/linux/udp_bus.hpp: the software CAN bus for machines without vcan: each frame is one UDP
// multicast datagram in python-can 4.1's udp_multicast format (python_can_codec.hpp), so
// python-can tools join with
//   python3 -m can.logger -i udp_multicast -c 239.74.163.2 --port=43113 --hop-limit=0
// Safety: sending uses multicast TTL 0 and the loopback interface, and membership is taken on
// loopback only, so no frame leaves the machine (socket_options() reads back what the kernel
// has, for tests).
// python-can sends and joins on the interface of the group's route, which on an ordinary host is
// the default route's network interface, not lo. Both directions still meet without a route of
// their own: python-can's receiver gets our loopback datagrams because our membership makes lo
// accept the group, and ours gets python-can's (looped back on that interface, TTL 0, never
// transmitted) because the receiving socket keeps IP_MULTICAST_ALL. We never join on a network
// interface ourselves: the membership report would leave the machine. open_udp_bus() detects the
// case and says so in its notice (multicast_route.hpp).
// Own frames: multicast loopback delivers a datagram to every local member, including us; we
// send from a separate ephemeral-port socket and drop datagrams from that port, which gives
// SocketCAN's default (no echo to the sending socket). Filters are applied in user space.
// Receive buffer: every member receives every frame (about 8000 datagrams/s with three drives at
// 1 kHz, each taking about 1 KiB of buffer in the kernel), so the kernel's default holds some
// 30 ms of the bus and a member not scheduled for longer loses the frames after. That suits the
// real-time members (the controller, hip-sim), for which a frame that old is stale anyway; a tool
// that is not real time (hipctl, whose reply would be among the lost) asks for
// kUdpReceiveBuffer, about half a second, with set_receive_buffer().
// Receive timestamps are the kernel's (SO_TIMESTAMPNS), converted to CLOCK_MONOTONIC; the
// datagram's own "timestamp" (the sender's wall clock) is ignored, as python-can does.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "hal/can.hpp"
#include "hal/linux/python_can_codec.hpp"
#include "hal/open_result.hpp"

namespace hip::hal {

inline constexpr std::string_view kUdpDefaultGroup = "239.74.163.2";  // python-can's IPv4 default
inline constexpr std::uint16_t kUdpDefaultPort = 43113;               // python-can's default
inline constexpr int kUdpReceiveBuffer = 4 << 20;  // bytes, for a member that is not real time

struct UdpBusCounters {
  std::uint64_t tx_frames = 0;
  std::uint64_t tx_queue_full = 0;
  std::uint64_t rx_frames = 0;
  std::uint64_t rx_own = 0;  // our own datagrams, dropped
  std::uint64_t rx_filtered = 0;
  std::uint64_t rx_malformed = 0;   // datagrams that are not python-can frames
  std::uint64_t rx_fd_skipped = 0;  // CAN FD frames (not for a classical CanBus)
};

// What the kernel says the sockets are set to (getsockopt), for the safety test.
struct UdpSocketOptions {
  int tx_ttl = -1;
  int tx_loop = -1;
  std::string tx_interface_addr;  // IP_MULTICAST_IF
  std::string tx_bound_addr;      // local address of the sending socket
  std::string rx_bound_addr;      // local address:port of the receiving socket
};

class UdpBus final : public CanBus {
 public:
  // Use open_udp_bus(); takes ownership of both sockets.
  UdpBus(int rx_fd, int tx_fd, std::uint32_t group_be, std::uint16_t port, std::uint16_t tx_port);
  ~UdpBus() override;
  UdpBus(const UdpBus&) = delete;
  UdpBus& operator=(const UdpBus&) = delete;

  SendStatus send(const CanFrame& frame) noexcept override;
  RecvResult receive(CanFrame& out, Nanos deadline) noexcept override;
  bool set_filters(std::span<const CanFilter> filters) noexcept override;
  bool set_receive_buffer(int bytes) noexcept;  // SO_RCVBUF(FORCE) of the receiving socket
  BusState state() const noexcept override { return BusState::kErrorActive; }
  std::string_view name() const noexcept override { return name_; }

  const UdpBusCounters& counters() const noexcept { return counters_; }
  UdpSocketOptions socket_options() const;

 private:
  bool accepts(const CanFrame& f) const noexcept;

  int rx_fd_;
  int tx_fd_;
  std::uint32_t group_be_;
  std::uint16_t port_;
  std::uint16_t tx_port_;
  std::string name_;
  std::array<CanFilter, kMaxFilters> filters_{};
  std::size_t filter_count_ = 0;
  std::array<std::uint8_t, 4096> rx_buf_{};  // python-can's max_buffer
  UdpBusCounters counters_{};
};

// `group`: an IPv4 multicast address (224.0.0.0/4). One line on failure (bad address, no
// loopback multicast, port in use without SO_REUSEADDR).
OpenBusResult open_udp_bus(std::string_view group = kUdpDefaultGroup,
                           std::uint16_t port = kUdpDefaultPort);

}  // namespace hip::hal
