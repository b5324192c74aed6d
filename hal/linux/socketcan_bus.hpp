// hal/linux/socketcan_bus.hpp: hal::CanBus over a Linux SocketCAN raw socket (can0, vcan0).
// Kernel documentation: Documentation/networking/can.rst (linux/can/raw.h, linux/can/error.h).
// - acceptance filters go to the kernel (CAN_RAW_FILTER), so rejected frames never wake us;
// - error frames are requested with CAN_RAW_ERR_FILTER and decoded into ErrorEvent values;
// - receive deadlines use ppoll with an absolute CLOCK_MONOTONIC deadline (fd_wait.hpp);
// - receive timestamps are the kernel's (SO_TIMESTAMPNS), converted to CLOCK_MONOTONIC;
// - send never blocks: ENOBUFS/EAGAIN (the interface's tx queue is full) is kQueueFull;
// - an interface that is down gives kDown, a controller in bus-off gives kBusOff.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "hal/can.hpp"
#include "hal/open_result.hpp"

namespace hip::hal {

struct SocketCanOptions {
  bool receive_own = false;  // CAN_RAW_RECV_OWN_MSGS
  bool error_frames = true;  // CAN_RAW_ERR_FILTER = CAN_ERR_MASK
};

struct SocketCanCounters {
  std::uint64_t tx_frames = 0;
  std::uint64_t tx_queue_full = 0;
  std::uint64_t rx_frames = 0;
  std::uint64_t rx_error_frames = 0;
  std::uint64_t rx_dropped_kernel = 0;  // SO_RXQ_OVFL: frames the kernel dropped for this socket
};

class SocketCanBus final : public CanBus {
 public:
  // Use open_socketcan(); this takes ownership of a bound socket.
  SocketCanBus(int fd, unsigned ifindex, std::string ifname, const SocketCanOptions& options);
  ~SocketCanBus() override;
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;

  SendStatus send(const CanFrame& frame) noexcept override;
  RecvResult receive(CanFrame& out, Nanos deadline) noexcept override;
  bool set_filters(std::span<const CanFilter> filters) noexcept override;
  BusState state() const noexcept override;
  std::string_view name() const noexcept override { return name_; }

  std::string_view interface_name() const noexcept { return ifname_; }
  int fd() const noexcept { return fd_; }
  const SocketCanCounters& counters() const noexcept { return counters_; }

 private:
  bool interface_up() const noexcept;
  void note_error(const ErrorEvent& e) noexcept;

  int fd_;
  unsigned ifindex_;
  std::string ifname_;
  std::string name_;
  BusState state_ = BusState::kErrorActive;  // as last reported by error frames
  SocketCanCounters counters_{};
  std::uint32_t last_drop_count_ = 0;
};

// Decodes a Linux CAN error frame (can_id with CAN_ERR_FLAG, 8 data bytes) into an event;
// exposed for tests. `previous` is the state before this frame.
ErrorEvent decode_error_frame(std::uint32_t can_id, const std::array<std::uint8_t, 8>& data,
                              BusState previous) noexcept;

// "vcan0" (not "socketcan:vcan0"). Fails with one line when the interface does not exist, is
// not a CAN interface, or the kernel has no CAN support.
OpenBusResult open_socketcan(std::string_view ifname, const SocketCanOptions& options = {});

}  // namespace hip::hal
