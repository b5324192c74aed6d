// firmware/port/stm32f405/bxcan_frames.hpp: hal::CanFrame <-> bxCAN mailbox words, and the error
// status register (CAN_ESR) -> hal::ErrorEvent (RM0090 sections 32.9.2-32.9.3; fault confinement
// per ISO 11898-1 section 12: error warning at 96, error passive at 128, bus-off above 255).
// Mailbox identifier layout: STID[10:0] bits 31:21 or EXID[28:0] bits 31:3, IDE bit 2, RTR bit 1,
// TXRQ bit 0 (transmit only). Data: byte 0 in the low byte of TDLR/RDLR, byte 4 of TDHR/RDHR.
// Pure, unit-tested on the host; bxcan.cpp moves these words to and from the registers.
#pragma once

#include <cstdint>

#include "hal/can.hpp"

namespace hip::port {

struct MailboxWords {
  std::uint32_t ir = 0;   // TIxR / RIxR (without TXRQ)
  std::uint32_t dtr = 0;  // TDTxR / RDTxR: DLC in bits 3:0 (RX: filter match index 15:8)
  std::uint32_t dlr = 0;  // data bytes 0..3
  std::uint32_t dhr = 0;  // data bytes 4..7
};

constexpr MailboxWords mailbox_from_frame(const hal::CanFrame& f) {
  MailboxWords w{};
  w.ir = (f.extended ? (f.id & hal::kExtIdMask) << 3 | (1u << 2) : (f.id & hal::kStdIdMask) << 21) |
         (f.rtr ? 1u << 1 : 0u);
  w.dtr = f.len & 0xFu;
  for (unsigned i = 0; i < 4; ++i) {
    w.dlr |= std::uint32_t{f.data[i]} << (8 * i);
    w.dhr |= std::uint32_t{f.data[i + 4]} << (8 * i);
  }
  return w;
}

constexpr hal::CanFrame frame_from_mailbox(const MailboxWords& w) {
  hal::CanFrame f{};
  f.extended = (w.ir & (1u << 2)) != 0;
  f.rtr = (w.ir & (1u << 1)) != 0;
  f.id = f.extended ? (w.ir >> 3) & hal::kExtIdMask : (w.ir >> 21) & hal::kStdIdMask;
  const std::uint32_t dlc = w.dtr & 0xFu;
  f.len = static_cast<std::uint8_t>(dlc > 8 ? 8 : dlc);  // DLC 9..15 still means 8 data bytes
  for (unsigned i = 0; i < 4; ++i) {
    f.data[i] = static_cast<std::uint8_t>(w.dlr >> (8 * i));
    f.data[i + 4] = static_cast<std::uint8_t>(w.dhr >> (8 * i));
  }
  return f;
}

// Linux CAN_ERR_* class bits (linux/can/error.h) so every backend reports errors the same way.
inline constexpr std::uint32_t kErrClassCrtl = 0x04u;  // controller problem (warning/passive)
inline constexpr std::uint32_t kErrClassProt = 0x08u;  // protocol violation (last error code)
inline constexpr std::uint32_t kErrClassBusOff = 0x40u;

constexpr hal::ErrorEvent error_from_esr(std::uint32_t esr) {
  hal::ErrorEvent e{};
  e.tx_errors = static_cast<std::uint8_t>(esr >> 16);
  e.rx_errors = static_cast<std::uint8_t>(esr >> 24);
  if (esr & (1u << 2)) {
    e.state = hal::BusState::kBusOff;
    e.error_class |= kErrClassBusOff;
  } else if (esr & (1u << 1)) {
    e.state = hal::BusState::kErrorPassive;
    e.error_class |= kErrClassCrtl;
  } else if (esr & (1u << 0)) {
    e.state = hal::BusState::kErrorWarning;
    e.error_class |= kErrClassCrtl;
  }
  const std::uint32_t lec = (esr >> 4) & 0x7u;  // 0 = no error, 7 = set by software
  if (lec != 0 && lec != 7) e.error_class |= kErrClassProt;
  return e;
}

}  // namespace hip::port
