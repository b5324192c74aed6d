// firmware/port/stm32f405/bxcan.cpp: register-level bxCAN driver (RM0090 section 32.7: init
// mode, filter init mode, transmit and receive handling). QEMU's netduinoplus2 has no bxCAN (the
// CAN1 window reads as zero), so init() reports kInitModeTimeout there; the pure parts (timing,
// filters, mailbox words, ESR) are tested on the host in tests/mcu.
#include "firmware/port/stm32f405/bxcan.hpp"

#include "firmware/port/stm32f405/bxcan_frames.hpp"
#include "firmware/port/stm32f405/gpio.hpp"
#include "firmware/port/stm32f405/registers.hpp"

namespace hip::port {
namespace {

BxCan* g_active = nullptr;  // the instance the CAN1 vectors serve

// INAK follows INRQ after the current frame (at most ~130 us at 1 Mbit/s) or after 11 recessive
// bits; 200000 polls is over 10 ms even at 168 MHz.
constexpr std::uint32_t kModeWaitPolls = 200'000;

volatile std::uint32_t& can_reg(std::uintptr_t offset) { return reg(can::kCan1 + offset); }

bool wait_inak(bool set) {
  for (std::uint32_t i = 0; i < kModeWaitPolls; ++i) {
    if (((can_reg(can::kMsr) & can::kMsrInak) != 0) == set) return true;
  }
  return false;
}

void configure_pins(const CanPins& pins) {
  // High speed; RX pulled up so a missing transceiver reads recessive.
  gpio::set_alternate(pins.rx, gpio::Pull::kUp);
  gpio::set_alternate(pins.tx, gpio::Pull::kNone);
}

}  // namespace

bool BxCan::enter_init_mode() noexcept {
  can_reg(can::kMcr) = (can_reg(can::kMcr) & ~can::kMcrSleep) | can::kMcrInrq;
  return wait_inak(true);
}

bool BxCan::leave_init_mode() noexcept {
  can_reg(can::kMcr) &= ~can::kMcrInrq;
  return wait_inak(false);
}

CanInitStatus BxCan::init(const ClockRates& rates, const CanPins& pins,
                          std::uint32_t bitrate) noexcept {
  timing_ = can_bit_timing(rates.apb1_hz, bitrate);
  if (!timing_.ok) return CanInitStatus::kNoBitTiming;
  reg(rcc::kApb1enr) |= rcc::kApb1Can1;
  configure_pins(pins);
  g_active = this;
  if (!enter_init_mode()) return CanInitStatus::kInitModeTimeout;
  // Automatic bus-off recovery, transmit in request order, automatic retransmission on.
  can_reg(can::kMcr) = can::kMcrInrq | can::kMcrAbom | can::kMcrTxfp;
  can_reg(can::kBtr) = can_btr_value(timing_);
  if (!set_filters({})) return CanInitStatus::kInitModeTimeout;
  can_reg(can::kIer) = can::kIerTmeie | can::kIerFmpie0 | can::kIerFmpie1 | can::kIerEwgie |
                       can::kIerEpvie | can::kIerBofie | can::kIerErrie;
  for (unsigned irq : {irq::kCan1Tx, irq::kCan1Rx0, irq::kCan1Rx1, irq::kCan1Sce}) {
    nvic_set_priority(irq, kIrqPriority);
    nvic_enable(irq);
  }
  if (!leave_init_mode()) return CanInitStatus::kNormalModeTimeout;
  up_ = true;
  return CanInitStatus::kOk;
}

bool BxCan::write_filters(const FilterBanks& banks) noexcept {
  // Filter init mode; CAN2SB = 27 gives banks 0..26 to CAN1.
  can_reg(can::kFmr) = (27u << 8) | can::kFmrFinit;
  can_reg(can::kFa1r) = 0;
  std::uint32_t scale = 0, fifo = 0, active = 0;
  for (std::size_t i = 0; i < banks.count; ++i) {
    const auto bit = 1u << i;
    scale |= bit;  // 32-bit scale; FM1R stays 0 (identifier-mask mode)
    if (banks.bank[i].fifo != 0) fifo |= bit;
    active |= bit;
    can_reg(can::filter_reg(static_cast<unsigned>(i), 0)) = banks.bank[i].id;
    can_reg(can::filter_reg(static_cast<unsigned>(i), 1)) = banks.bank[i].mask;
  }
  can_reg(can::kFm1r) = 0;
  can_reg(can::kFs1r) = scale;
  can_reg(can::kFfa1r) = fifo;
  can_reg(can::kFa1r) = active;
  can_reg(can::kFmr) = 27u << 8;
  return true;
}

bool BxCan::set_filters(std::span<const hal::CanFilter> filters) noexcept {
  const FilterBanks banks = encode_filters(filters);
  if (!banks.ok) return false;
  filter_count_ = filters.size();
  for (std::size_t i = 0; i < filters.size(); ++i) filters_[i] = filters[i];
  return write_filters(banks);
}

hal::SendStatus BxCan::send(const hal::CanFrame& frame) noexcept {
  if (!frame.valid() || frame.len > 8) return hal::SendStatus::kInvalidFrame;
  if (!up_) return hal::SendStatus::kDown;
  if (state() == hal::BusState::kBusOff) return hal::SendStatus::kBusOff;
  if (!tx_ring_.push(frame)) return hal::SendStatus::kQueueFull;
  nvic_set_pending(irq::kCan1Tx);  // the TX interrupt moves it into a free mailbox
  return hal::SendStatus::kOk;
}

void BxCan::on_tx_interrupt() noexcept {
  can_reg(can::kTsr) = can::kTsrRqcp0 | can::kTsrRqcp1 | can::kTsrRqcp2;  // write 1 to clear
  for (unsigned m = 0; m < 3; ++m) {
    if ((can_reg(can::kTsr) & (can::kTsrTme0 << m)) == 0) continue;
    hal::CanFrame f;
    if (!tx_ring_.pop(f)) return;
    const MailboxWords w = mailbox_from_frame(f);
    const std::uintptr_t mb = can::tx_mailbox(m);
    can_reg(mb + can::kDtr) = w.dtr;
    can_reg(mb + can::kDlr) = w.dlr;
    can_reg(mb + can::kDhr) = w.dhr;
    can_reg(mb + can::kIr) = w.ir | can::kTirTxrq;
    ++counters_.tx_frames;
  }
}

void BxCan::on_rx_interrupt(unsigned fifo) noexcept {
  const std::uintptr_t rfr = fifo == 0 ? can::kRf0r : can::kRf1r;
  const std::uintptr_t mb = can::rx_fifo(fifo);
  if (can_reg(rfr) & can::kRfrFovr) {
    ++counters_.rx_overruns;
    can_reg(rfr) = can::kRfrFovr;
  }
  // Bounded by the FIFO depth (3) so a stuck register cannot hold the interrupt forever.
  for (unsigned n = 0; n < 3 && (can_reg(rfr) & can::kRfrFmpMask) != 0; ++n) {
    MailboxWords w{can_reg(mb + can::kIr), can_reg(mb + can::kDtr), can_reg(mb + can::kDlr),
                   can_reg(mb + can::kDhr)};
    can_reg(rfr) = can::kRfrRfom;
    hal::CanFrame f = frame_from_mailbox(w);
    f.timestamp = clock_.now();
    ++counters_.rx_frames;
    if (!rx_ring_.push(f)) ++counters_.rx_dropped;
  }
}

void BxCan::on_status_interrupt() noexcept {
  can_reg(can::kMsr) = can::kMsrErri;  // write 1 to clear
  ++counters_.status_changes;
  error_ring_.push(error_from_esr(can_reg(can::kEsr)));  // full: the latest state() still tells
}

hal::RecvResult BxCan::receive(hal::CanFrame& out, hal::Nanos deadline) noexcept {
  if (!up_) return {hal::RecvStatus::kDown, {}};
  for (;;) {
    hal::ErrorEvent e;
    if (error_ring_.pop(e)) return {hal::RecvStatus::kError, e};
    while (rx_ring_.pop(out)) {
      if (filter_count_ == 0) return {hal::RecvStatus::kFrame, {}};
      for (std::size_t i = 0; i < filter_count_; ++i) {
        if (hal::filter_matches(filters_[i], out)) return {hal::RecvStatus::kFrame, {}};
      }
    }
    if (clock_.now() >= deadline) return {hal::RecvStatus::kTimeout, {}};
    wait_for_interrupt();  // sleeps until the next interrupt (a frame, a status change, the tick)
  }
}

hal::BusState BxCan::state() const noexcept {
  if (!up_) return hal::BusState::kDown;
  return error_from_esr(can_reg(can::kEsr)).state;
}

}  // namespace hip::port

extern "C" {
void CAN1_TX_IRQHandler() {
  if (hip::port::g_active) hip::port::g_active->on_tx_interrupt();
}
void CAN1_RX0_IRQHandler() {
  if (hip::port::g_active) hip::port::g_active->on_rx_interrupt(0);
}
void CAN1_RX1_IRQHandler() {
  if (hip::port::g_active) hip::port::g_active->on_rx_interrupt(1);
}
void CAN1_SCE_IRQHandler() {
  if (hip::port::g_active) hip::port::g_active->on_status_interrupt();
}
}
