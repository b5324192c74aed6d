// hal/linux/socketcan_bus.cpp: the SocketCAN raw-socket backend (see the header).
#include "hal/linux/socketcan_bus.hpp"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <net/if_arp.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <vector>

#include "hal/linux/fd_wait.hpp"
#include "hal/linux/monotonic_clock.hpp"

namespace hip::hal {

namespace {

std::string errno_text(int e) { return std::strerror(e); }

can_frame to_kernel(const CanFrame& f) noexcept {
  can_frame k{};
  k.can_id = f.id | (f.extended ? CAN_EFF_FLAG : 0u) | (f.rtr ? CAN_RTR_FLAG : 0u);
  k.len = f.len;
  if (!f.rtr) std::copy_n(f.data.begin(), f.len, k.data);
  return k;
}

}  // namespace

ErrorEvent decode_error_frame(std::uint32_t can_id, const std::array<std::uint8_t, 8>& data,
                              BusState previous) noexcept {
  ErrorEvent e;
  e.error_class = can_id & CAN_ERR_MASK;
  e.state = previous == BusState::kDown ? BusState::kErrorActive : previous;
  const std::uint8_t ctrl = data[1];
  if (e.error_class & CAN_ERR_CRTL) {
    if (ctrl & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) {
      e.state = BusState::kErrorPassive;
    } else if (ctrl & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) {
      e.state = BusState::kErrorWarning;
    } else if (ctrl & CAN_ERR_CRTL_ACTIVE) {
      e.state = BusState::kErrorActive;
    }
  }
  if (e.error_class & CAN_ERR_RESTARTED) e.state = BusState::kErrorActive;
  if (e.error_class & CAN_ERR_BUSOFF) e.state = BusState::kBusOff;
  // Error counters are in bytes 6 and 7 (flagged by CAN_ERR_CNT in newer kernels; older
  // drivers fill them without the flag).
  e.tx_errors = data[6];
  e.rx_errors = data[7];
  return e;
}

SocketCanBus::SocketCanBus(int fd, unsigned ifindex, std::string ifname, const SocketCanOptions&)
    : fd_(fd), ifindex_(ifindex), ifname_(std::move(ifname)), name_("socketcan:" + ifname_) {}

SocketCanBus::~SocketCanBus() {
  if (fd_ >= 0) ::close(fd_);
}

bool SocketCanBus::interface_up() const noexcept {
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, ifname_.c_str(), IFNAMSIZ - 1);
  if (ioctl(fd_, SIOCGIFFLAGS, &ifr) != 0) return false;
  return (ifr.ifr_flags & IFF_UP) != 0;
}

BusState SocketCanBus::state() const noexcept { return interface_up() ? state_ : BusState::kDown; }

void SocketCanBus::note_error(const ErrorEvent& e) noexcept { state_ = e.state; }

SendStatus SocketCanBus::send(const CanFrame& frame) noexcept {
  if (!frame.valid() || frame.len > CAN_MAX_DLEN) return SendStatus::kInvalidFrame;
  if (state_ == BusState::kBusOff) return SendStatus::kBusOff;
  const can_frame k = to_kernel(frame);
  const ssize_t n = ::send(fd_, &k, sizeof k, MSG_DONTWAIT);
  if (n == static_cast<ssize_t>(sizeof k)) {
    ++counters_.tx_frames;
    return SendStatus::kOk;
  }
  switch (n < 0 ? errno : EIO) {
    case ENOBUFS:
    case EAGAIN:
      ++counters_.tx_queue_full;
      return SendStatus::kQueueFull;
    case ENETDOWN:
    case ENXIO:
    case ENODEV:
      return SendStatus::kDown;
    default:
      return SendStatus::kIoError;
  }
}

RecvResult SocketCanBus::receive(CanFrame& out, Nanos deadline) noexcept {
  RecvResult result;
  for (;;) {
    can_frame k{};
    iovec iov{&k, sizeof k};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t))];
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n < 0) {
      const int e = errno;
      if (e == EAGAIN || e == EWOULDBLOCK) {
        const WaitResult w = wait_readable(fd_, deadline);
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
      if (e == EINTR) continue;
      // The kernel reports an interface going down as ENETDOWN on the socket.
      result.status =
          (e == ENETDOWN || e == ENODEV || e == ENXIO) ? RecvStatus::kDown : RecvStatus::kIoError;
      if (result.status == RecvStatus::kDown) state_ = BusState::kDown;
      return result;
    }
    if (n != static_cast<ssize_t>(sizeof k)) continue;  // not a classical frame (CAN FD is off)
    Nanos stamp = 0;
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SO_TIMESTAMPNS) {
        timespec ts{};
        std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
        stamp = static_cast<Nanos>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec - realtime_offset();
      } else if (c->cmsg_type == SO_RXQ_OVFL) {
        std::uint32_t drops = 0;
        std::memcpy(&drops, CMSG_DATA(c), sizeof drops);
        counters_.rx_dropped_kernel += drops - last_drop_count_;
        last_drop_count_ = drops;
      }
    }
    if (stamp == 0) stamp = monotonic_clock().now();
    if (state_ == BusState::kDown) state_ = BusState::kErrorActive;  // frames flow again
    if (k.can_id & CAN_ERR_FLAG) {
      std::array<std::uint8_t, 8> data{};
      std::copy_n(k.data, 8, data.begin());
      result.status = RecvStatus::kError;
      result.error = decode_error_frame(k.can_id, data, state_);
      note_error(result.error);
      ++counters_.rx_error_frames;
      return result;
    }
    out = CanFrame{};
    out.extended = (k.can_id & CAN_EFF_FLAG) != 0;
    out.rtr = (k.can_id & CAN_RTR_FLAG) != 0;
    out.id = k.can_id & (out.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
    out.len = std::min<std::uint8_t>(k.len, CAN_MAX_DLEN);
    if (!out.rtr) std::copy_n(k.data, out.len, out.data.begin());
    out.timestamp = stamp;
    ++counters_.rx_frames;
    // A frame received means the controller is on the bus again after a bus-off restart.
    if (state_ == BusState::kBusOff) state_ = BusState::kErrorActive;
    result.status = RecvStatus::kFrame;
    return result;
  }
}

bool SocketCanBus::set_filters(std::span<const CanFilter> filters) noexcept {
  if (filters.size() > kMaxFilters) return false;
  std::array<can_filter, kMaxFilters> k{};
  std::size_t count = 0;
  for (const CanFilter& f : filters) {
    can_filter& c = k[count++];
    c.can_id =
        (f.id & (f.extended ? CAN_EFF_MASK : CAN_SFF_MASK)) | (f.extended ? CAN_EFF_FLAG : 0u);
    c.can_mask = (f.mask & CAN_EFF_MASK) | (f.match_ext ? CAN_EFF_FLAG : 0u);
  }
  if (count == 0) {  // an empty kernel filter list would receive nothing: accept all instead
    k[0] = can_filter{0, 0};
    count = 1;
  }
  return setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, k.data(),
                    static_cast<socklen_t>(count * sizeof(can_filter))) == 0;
}

OpenBusResult open_socketcan(std::string_view ifname_view, const SocketCanOptions& options) {
  const std::string ifname(ifname_view);
  const std::string bus = "socketcan:" + ifname;
  if (ifname.empty()) return OpenBusResult::fail("bus '" + bus + "': missing the interface name");
  if (ifname.size() >= IFNAMSIZ)
    return OpenBusResult::fail("bus '" + bus + "': interface name longer than 15 characters");
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC | SOCK_NONBLOCK, CAN_RAW);
  if (fd < 0) {
    return OpenBusResult::fail("bus '" + bus + "': cannot open a CAN socket (" + errno_text(errno) +
                               "; is the kernel's can-raw module loaded?)");
  }
  auto fail = [&](const std::string& why) {
    ::close(fd);
    return OpenBusResult::fail("bus '" + bus + "': " + why);
  };
  const unsigned index = if_nametoindex(ifname.c_str());
  if (index == 0) return fail("no such network interface '" + ifname + "'");
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, ifname.c_str(), IFNAMSIZ - 1);
  if (ioctl(fd, SIOCGIFHWADDR, &ifr) == 0 && ifr.ifr_hwaddr.sa_family != ARPHRD_CAN) {
    return fail("'" + ifname + "' is not a CAN interface");
  }
  const int on = 1;
  const int off = 0;
  const can_err_mask_t err_mask = options.error_frames ? CAN_ERR_MASK : 0;
  const int own = options.receive_own ? 1 : 0;
  if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) != 0 ||
      setsockopt(fd, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof own) != 0 ||
      setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &off, sizeof off) != 0 ||
      setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) != 0) {
    return fail("cannot set socket options (" + errno_text(errno) + ")");
  }
  setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on);  // drop counts: optional
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(index);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    return fail("cannot bind to '" + ifname + "' (" + errno_text(errno) + ")");
  }
  return OpenBusResult::ok(std::make_unique<SocketCanBus>(fd, index, ifname, options));
}

}  // namespace hip::hal
