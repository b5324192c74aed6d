// firmware/port/stm32f405/bxcan_filters.hpp: hal::CanFilter list -> bxCAN filter banks in 32-bit
// identifier-mask mode (RM0090 section 32.7.4, figure 342). Register layout of both the identifier
// (CAN_FiR1) and the mask (CAN_FiR2): STID[10:0] in bits 31:21, EXID[17:0] in bits 20:3, IDE in
// bit 2, RTR in bit 1. A standard id sits in STID; a 29-bit id fills STID:EXID from bit 3 up.
// The hal filter's "match_ext = false" (either frame type) cannot be one bank, because the two
// types put the id in different bits: it takes two banks, one per type, each with IDE fixed.
// RTR is never compared (the hal filter has no RTR field). Pure, unit-tested on the host.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "hal/can.hpp"

namespace hip::port {

// Banks 0..26 belong to CAN1 when CAN2SB = 27 (CAN2 is unused on this board).
inline constexpr std::size_t kCan1FilterBanks = 27;

struct FilterBank {
  std::uint32_t id = 0;    // CAN_FiR1
  std::uint32_t mask = 0;  // CAN_FiR2
  std::uint8_t fifo = 0;   // FIFO assignment (CAN_FFA1R bit)
};

struct FilterBanks {
  bool ok = false;
  std::size_t count = 0;
  std::array<FilterBank, kCan1FilterBanks> bank{};
};

inline constexpr std::uint32_t kFilterIde = 1u << 2;

constexpr std::uint32_t filter_id_bits(std::uint32_t id, bool extended) {
  return extended ? ((id & hal::kExtIdMask) << 3) | kFilterIde : (id & hal::kStdIdMask) << 21;
}

// The mask register for one frame type: compare the masked id bits and (always) IDE, so a bank
// for standard ids never passes an extended frame whose top bits happen to match.
constexpr std::uint32_t filter_mask_bits(std::uint32_t mask, bool extended) {
  return (extended ? (mask & hal::kExtIdMask) << 3 : (mask & hal::kStdIdMask) << 21) | kFilterIde;
}

// Banks alternate between FIFO 0 and FIFO 1 so both 3-deep hardware FIFOs buffer traffic. An empty
// list gives one accept-all bank (mask 0), as the hal contract says no filters pass everything.
constexpr FilterBanks encode_filters(std::span<const hal::CanFilter> filters) {
  FilterBanks out{};
  auto push = [&out](std::uint32_t id, std::uint32_t mask) {
    if (out.count == kCan1FilterBanks) return false;
    out.bank[out.count] = {id, mask, static_cast<std::uint8_t>(out.count % 2)};
    ++out.count;
    return true;
  };
  if (filters.empty()) {
    out.ok = push(0, 0);
    return out;
  }
  if (filters.size() > hal::kMaxFilters) return out;
  for (const auto& f : filters) {
    if (f.match_ext) {
      const std::uint32_t id_bits = f.extended ? hal::kExtIdMask : hal::kStdIdMask;
      if ((f.id & f.mask & ~id_bits) != 0) continue;  // matches no frame of its type
      if (!push(filter_id_bits(f.id, f.extended), filter_mask_bits(f.mask, f.extended))) return out;
    } else {
      // Either type: the same id/mask applied to an 11-bit and to a 29-bit identifier. If the
      // masked id needs bits above bit 10, no 11-bit identifier can match: no standard bank.
      const bool std_possible = (f.id & f.mask & ~hal::kStdIdMask) == 0;
      if (std_possible && !push(filter_id_bits(f.id, false), filter_mask_bits(f.mask, false))) {
        return out;
      }
      if (!push(filter_id_bits(f.id, true), filter_mask_bits(f.mask, true))) return out;
    }
  }
  out.ok = true;
  return out;
}

// What the hardware does with one bank, for testing the encoding against hal::filter_matches:
// the received identifier register (CAN_RIxR) has the same layout as FiR1.
constexpr std::uint32_t rx_identifier_bits(const hal::CanFrame& f) {
  return filter_id_bits(f.id, f.extended) | (f.rtr ? 1u << 1 : 0u);
}

constexpr bool bank_accepts(const FilterBank& b, const hal::CanFrame& f) {
  return ((rx_identifier_bits(f) ^ b.id) & b.mask) == 0;
}

}  // namespace hip::port
