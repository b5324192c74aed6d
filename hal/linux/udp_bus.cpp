// hal/linux/udp_bus.cpp: sockets, loopback-only multicast and framing of the software bus.
#include "hal/linux/udp_bus.hpp"

#include <arpa/inet.h>
#include <net/if.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "hal/linux/fd_wait.hpp"
#include "hal/linux/monotonic_clock.hpp"

namespace hip::hal {

namespace {

std::string addr_text(const sockaddr_in& a) {
  char buf[INET_ADDRSTRLEN] = {};
  inet_ntop(AF_INET, &a.sin_addr, buf, sizeof buf);
  return std::string(buf) + ":" + std::to_string(ntohs(a.sin_port));
}

std::string in_addr_text(in_addr a) {
  char buf[INET_ADDRSTRLEN] = {};
  inet_ntop(AF_INET, &a, buf, sizeof buf);
  return buf;
}

}  // namespace

UdpBus::UdpBus(int rx_fd, int tx_fd, std::uint32_t group_be, std::uint16_t port,
               std::uint16_t tx_port)
    : rx_fd_(rx_fd), tx_fd_(tx_fd), group_be_(group_be), port_(port), tx_port_(tx_port) {
  in_addr g{};
  g.s_addr = group_be;
  name_ = "udp:" + in_addr_text(g) + ":" + std::to_string(port);
}

UdpBus::~UdpBus() {
  ::close(rx_fd_);
  ::close(tx_fd_);
}

UdpSocketOptions UdpBus::socket_options() const {
  UdpSocketOptions o;
  unsigned char ttl = 0xFF, loop = 0xFF;
  socklen_t len = sizeof ttl;
  if (getsockopt(tx_fd_, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, &len) == 0) o.tx_ttl = ttl;
  len = sizeof loop;
  if (getsockopt(tx_fd_, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, &len) == 0) o.tx_loop = loop;
  in_addr ifaddr{};
  len = sizeof ifaddr;
  if (getsockopt(tx_fd_, IPPROTO_IP, IP_MULTICAST_IF, &ifaddr, &len) == 0)
    o.tx_interface_addr = in_addr_text(ifaddr);
  sockaddr_in a{};
  len = sizeof a;
  if (getsockname(tx_fd_, reinterpret_cast<sockaddr*>(&a), &len) == 0)
    o.tx_bound_addr = in_addr_text(a.sin_addr);
  len = sizeof a;
  if (getsockname(rx_fd_, reinterpret_cast<sockaddr*>(&a), &len) == 0)
    o.rx_bound_addr = addr_text(a);
  return o;
}

// FORCE (root) passes net.core.rmem_max, else the kernel caps the request there.
bool UdpBus::set_receive_buffer(int bytes) noexcept {
  if (setsockopt(rx_fd_, SOL_SOCKET, SO_RCVBUFFORCE, &bytes, sizeof bytes) == 0) return true;
  return setsockopt(rx_fd_, SOL_SOCKET, SO_RCVBUF, &bytes, sizeof bytes) == 0;
}

bool UdpBus::set_filters(std::span<const CanFilter> filters) noexcept {
  if (filters.size() > kMaxFilters) return false;
  std::copy(filters.begin(), filters.end(), filters_.begin());
  filter_count_ = filters.size();
  return true;
}

bool UdpBus::accepts(const CanFrame& f) const noexcept {
  if (filter_count_ == 0) return true;
  for (std::size_t i = 0; i < filter_count_; ++i) {
    if (filter_matches(filters_[i], f)) return true;
  }
  return false;
}

SendStatus UdpBus::send(const CanFrame& frame) noexcept {
  std::array<std::uint8_t, kPythonCanMaxDatagram> buf;
  const double wall = static_cast<double>(monotonic_clock().now() + realtime_offset()) * 1e-9;
  const std::size_t n = encode_python_can(frame, wall, buf);
  if (n == 0) return SendStatus::kInvalidFrame;
  sockaddr_in dst{};
  dst.sin_family = AF_INET;
  dst.sin_port = htons(port_);
  dst.sin_addr.s_addr = group_be_;
  const ssize_t sent =
      ::sendto(tx_fd_, buf.data(), n, MSG_DONTWAIT, reinterpret_cast<sockaddr*>(&dst), sizeof dst);
  if (sent == static_cast<ssize_t>(n)) {
    ++counters_.tx_frames;
    return SendStatus::kOk;
  }
  if (sent < 0 && (errno == EAGAIN || errno == ENOBUFS)) {
    ++counters_.tx_queue_full;
    return SendStatus::kQueueFull;
  }
  if (sent < 0 && (errno == ENETDOWN || errno == ENETUNREACH)) return SendStatus::kDown;
  return SendStatus::kIoError;
}

RecvResult UdpBus::receive(CanFrame& out, Nanos deadline) noexcept {
  RecvResult result;
  for (;;) {
    sockaddr_in src{};
    iovec iov{rx_buf_.data(), rx_buf_.size()};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec))];
    msghdr msg{};
    msg.msg_name = &src;
    msg.msg_namelen = sizeof src;
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    const ssize_t n = ::recvmsg(rx_fd_, &msg, MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) {
        result.status = RecvStatus::kIoError;
        return result;
      }
      const WaitResult w = wait_readable(rx_fd_, deadline);
      if (w == WaitResult::kTimeout) {
        result.status = RecvStatus::kTimeout;
        return result;
      }
      if (w == WaitResult::kError) {
        result.status = RecvStatus::kIoError;
        return result;
      }
      continue;
    }
    if (ntohs(src.sin_port) == tx_port_ && src.sin_addr.s_addr == htonl(INADDR_LOOPBACK)) {
      ++counters_.rx_own;
      continue;
    }
    Nanos stamp = 0;
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_TIMESTAMPNS) {
        timespec ts{};
        std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
        stamp = static_cast<Nanos>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec - realtime_offset();
      }
    }
    if (stamp == 0) stamp = monotonic_clock().now();
    PythonCanMessage m;
    if (decode_python_can(
            std::span<const std::uint8_t>(rx_buf_.data(), static_cast<std::size_t>(n)), m) !=
        DecodeStatus::kOk) {
      ++counters_.rx_malformed;
      continue;
    }
    if (m.is_fd) {
      ++counters_.rx_fd_skipped;
      continue;
    }
    if (m.is_error_frame) {
      result.status = RecvStatus::kError;
      result.error.error_class = m.frame.id;
      return result;
    }
    if (!accepts(m.frame)) {
      ++counters_.rx_filtered;
      continue;
    }
    out = m.frame;
    out.timestamp = stamp;
    ++counters_.rx_frames;
    result.status = RecvStatus::kFrame;
    return result;
  }
}

OpenBusResult open_udp_bus(std::string_view group_text, std::uint16_t port) {
  const std::string group(group_text);
  const std::string bus = "udp:" + group + ":" + std::to_string(port);
  in_addr g{};
  if (inet_pton(AF_INET, group.c_str(), &g) != 1) {
    return OpenBusResult::fail("bus '" + bus + "': '" + group + "' is not an IPv4 address");
  }
  if ((ntohl(g.s_addr) >> 28) != 0xE) {
    return OpenBusResult::fail("bus '" + bus + "': '" + group +
                               "' is not a multicast address (224.0.0.0/4)");
  }
  if (port == 0) return OpenBusResult::fail("bus '" + bus + "': port 0");
  const unsigned lo = if_nametoindex("lo");
  if (lo == 0) return OpenBusResult::fail("bus '" + bus + "': no loopback interface 'lo'");

  const int rx = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  const int tx = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  auto fail = [&](const std::string& what) {
    const std::string why = what + " (" + std::strerror(errno) + ")";
    if (rx >= 0) ::close(rx);
    if (tx >= 0) ::close(tx);
    return OpenBusResult::fail("bus '" + bus + "': " + why);
  };
  if (rx < 0 || tx < 0) return fail("cannot open UDP sockets");
  const int on = 1;
  const unsigned char ttl = 0;   // never leave the host
  const unsigned char loop = 1;  // other local members must see our frames
  ip_mreqn via_lo{};
  via_lo.imr_ifindex = static_cast<int>(lo);
  via_lo.imr_address.s_addr = htonl(INADDR_LOOPBACK);

  // Receiver: bound to the group address (only this group's datagrams), member on lo only.
  if (setsockopt(rx, SOL_SOCKET, SO_REUSEADDR, &on, sizeof on) != 0) return fail("SO_REUSEADDR");
  setsockopt(rx, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on);
  sockaddr_in rx_addr{};
  rx_addr.sin_family = AF_INET;
  rx_addr.sin_port = htons(port);
  rx_addr.sin_addr = g;
  if (::bind(rx, reinterpret_cast<sockaddr*>(&rx_addr), sizeof rx_addr) != 0)
    return fail("cannot bind the receiver");
  ip_mreqn join{};
  join.imr_multiaddr = g;
  join.imr_ifindex = static_cast<int>(lo);
  if (setsockopt(rx, IPPROTO_IP, IP_ADD_MEMBERSHIP, &join, sizeof join) != 0) {
    return fail("cannot join the group on the loopback interface");
  }
  // IP_MULTICAST_ALL stays on (the kernel's default), and must: a python-can peer on an ordinary
  // host sends on the interface of the default route, where its own receiver holds the
  // membership; the datagram then arrives on that interface, not on lo, and reaches a socket
  // with no membership there only through IP_MULTICAST_ALL. Other groups on the same port cannot
  // reach us either way, since the socket is bound to the group's address.

  // Sender: 127.0.0.1, ephemeral port (how we recognise our own datagrams), TTL 0, via lo.
  if (setsockopt(tx, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl) != 0)
    return fail("IP_MULTICAST_TTL");
  if (setsockopt(tx, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop) != 0)
    return fail("IP_MULTICAST_LOOP");
  if (setsockopt(tx, IPPROTO_IP, IP_MULTICAST_IF, &via_lo, sizeof via_lo) != 0)
    return fail("IP_MULTICAST_IF lo");
  sockaddr_in tx_addr{};
  tx_addr.sin_family = AF_INET;
  tx_addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::bind(tx, reinterpret_cast<sockaddr*>(&tx_addr), sizeof tx_addr) != 0)
    return fail("cannot bind the sender to 127.0.0.1");
  socklen_t len = sizeof tx_addr;
  getsockname(tx, reinterpret_cast<sockaddr*>(&tx_addr), &len);
  return OpenBusResult::ok(
      std::make_unique<UdpBus>(rx, tx, g.s_addr, port, ntohs(tx_addr.sin_port)));
}

}  // namespace hip::hal
