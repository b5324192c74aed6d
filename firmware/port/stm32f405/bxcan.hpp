// firmware/port/stm32f405/bxcan.hpp: hal::CanBus on the STM32F405's CAN1 (bxCAN, RM0090 chapter
// 32), on the board's pins (board.hpp; PB8 RX / PB9 TX, AF9, on both boards so far). Transmit:
// send() queues into a lock-free ring and pends the TX interrupt; only that interrupt writes the
// three hardware mailboxes (transmitted in request order, TXFP = 1). Receive: FIFO 0/1 interrupts
// copy frames into a ring the cycle drains with receive(). Status-change interrupt: bus-off,
// error-passive and error-warning from CAN_ESR become hal error events; bus-off recovery is
// automatic (ABOM: after 128 x 11 recessive bits, ISO 11898-1 section 12.1.4.2). All CAN interrupts
// share one priority, above the control tick, so the rings keep one producer and one consumer each.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>

#include "firmware/port/stm32f405/board.hpp"
#include "firmware/port/stm32f405/bxcan_filters.hpp"
#include "firmware/port/stm32f405/bxcan_timing.hpp"
#include "firmware/port/stm32f405/clock_plan.hpp"
#include "firmware/port/stm32f405/spsc_ring.hpp"
#include "hal/can.hpp"
#include "hal/clock.hpp"

namespace hip::port {

enum class CanInitStatus : std::uint8_t {
  kOk,
  kNoBitTiming,        // the APB1 clock cannot make the bit rate exactly
  kInitModeTimeout,    // INAK never rose: the peripheral is not clocked or not present
  kNormalModeTimeout,  // INAK never fell: no 11 recessive bits, i.e. no transceiver or bus
};

constexpr std::string_view can_init_status_name(CanInitStatus s) {
  switch (s) {
    case CanInitStatus::kOk:
      return "ok";
    case CanInitStatus::kNoBitTiming:
      return "no_bit_timing";
    case CanInitStatus::kInitModeTimeout:
      return "init_mode_timeout";
    case CanInitStatus::kNormalModeTimeout:
      return "normal_mode_timeout";
  }
  return "unknown";
}

struct BxCanCounters {
  std::uint32_t rx_frames = 0;
  std::uint32_t rx_dropped = 0;   // software ring full
  std::uint32_t rx_overruns = 0;  // hardware FIFO overrun (FOVR)
  std::uint32_t tx_frames = 0;    // handed to a mailbox
  std::uint32_t status_changes = 0;
};

class BxCan final : public hal::CanBus {
 public:
  static constexpr std::uint32_t kDefaultBitrate = 1'000'000;
  static constexpr unsigned kIrqPriority = 4;  // above the control tick (see systick_tick.hpp)

  explicit BxCan(const hal::Clock& clock) noexcept : clock_(clock) {}

  // Brings CAN1 up on `pins` at `bitrate`, accepting every frame. Never hangs: every wait is
  // bounded.
  CanInitStatus init(const ClockRates& rates, const CanPins& pins,
                     std::uint32_t bitrate = kDefaultBitrate) noexcept;

  hal::SendStatus send(const hal::CanFrame& frame) noexcept override;
  hal::RecvResult receive(hal::CanFrame& out, hal::Nanos deadline) noexcept override;
  bool set_filters(std::span<const hal::CanFilter> filters) noexcept override;
  hal::BusState state() const noexcept override;
  std::string_view name() const noexcept override { return "bxcan:can1"; }

  const CanBitTiming& bit_timing() const noexcept { return timing_; }
  const BxCanCounters& counters() const noexcept { return counters_; }

  // Interrupt entry points (called from the CAN1_* vectors in bxcan.cpp).
  void on_tx_interrupt() noexcept;
  void on_rx_interrupt(unsigned fifo) noexcept;
  void on_status_interrupt() noexcept;

 private:
  bool enter_init_mode() noexcept;
  bool leave_init_mode() noexcept;
  bool write_filters(const FilterBanks& banks) noexcept;

  const hal::Clock& clock_;
  CanBitTiming timing_{};
  bool up_ = false;
  SpscRing<hal::CanFrame, 32> tx_ring_{};
  SpscRing<hal::CanFrame, 64> rx_ring_{};
  SpscRing<hal::ErrorEvent, 8> error_ring_{};
  std::array<hal::CanFilter, hal::kMaxFilters> filters_{};  // exact software check on receive
  std::size_t filter_count_ = 0;
  BxCanCounters counters_{};
};

}  // namespace hip::port
