// firmware/port/stm32f405/semihosting_can.hpp: hal::CanBus for the closed-loop emulation image
// (hip_stm32f405_firmware_qemu): the production image with only bxCAN, which QEMU does not model,
// exchanged for this. Frames travel through two host pipes by semihosting (semihosting.hpp),
// "can_to_sim" and "can_from_sim" in QEMU's working directory, to the bridge (tests/mcu/
// qemu_bridge.cpp) that runs the emulated drives and the Simbody plant in the image's time.
// send() keeps the frame (stamped with the clock) for the next exchange. receive() hands out what
// the last exchange brought; when nothing is left it exchanges: the frames sent meanwhile go out,
// and the bridge brings drives and plant to the receive's deadline (or to now, for a poll) and
// answers with every frame they sent until then. A semihosting call stops the emulated CPU, and
// QEMU's -icount clock with it, so the exchange takes no emulated time: the image runs in
// lockstep with the simulated world, whatever the host's load. Not for a board: BKPT 0xAB faults
// without a debugger.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string_view>

#include "firmware/port/stm32f405/semihosting_can_wire.hpp"
#include "hal/can.hpp"
#include "hal/clock.hpp"

namespace hip::port {

class SemihostingCan final : public hal::CanBus {
 public:
  explicit SemihostingCan(const hal::Clock& clock) noexcept : clock_(clock) {}

  // Opens the two pipes (blocks until the bridge has opened its ends). False: no bridge.
  bool open() noexcept;

  hal::SendStatus send(const hal::CanFrame& frame) noexcept override;
  hal::RecvResult receive(hal::CanFrame& out, hal::Nanos deadline) noexcept override;
  bool set_filters(std::span<const hal::CanFilter> filters) noexcept override;
  hal::BusState state() const noexcept override;
  std::string_view name() const noexcept override { return "semihosting:can"; }

  std::uint32_t exchanges() const noexcept { return exchanges_; }

 private:
  bool exchange(hal::Nanos advance_to, hal::Nanos now) noexcept;  // now: the clock, just read

  const hal::Clock& clock_;
  int to_sim_ = -1, from_sim_ = -1;
  bool up_ = false;
  std::array<wire::Frame, wire::kMaxFrames> tx_{};
  std::uint32_t tx_count_ = 0;
  std::array<wire::Frame, wire::kMaxFrames> rx_{};
  std::uint32_t rx_count_ = 0, rx_next_ = 0;
  hal::Nanos advanced_to_ = -1;  // the time the bridge last brought its world to
  hal::Nanos rx_stamp_ = 0;      // when the frames in rx_ arrived (the exchange that brought them)
  std::array<hal::CanFilter, hal::kMaxFilters> filters_{};
  std::size_t filter_count_ = 0;
  std::uint32_t exchanges_ = 0;
};

}  // namespace hip::port
