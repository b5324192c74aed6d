// firmware/canopen/pdo_layout.hpp: which PDOs the master configures on every drive, as data.
// The drive configuration table (drive_config.hpp), the PDO codec and the bus-load figure
// (bus_load.hpp) all read this one description, so they cannot disagree.
//
// Why this layout (worst-case bits per 1 ms cycle at 1 Mbit/s, 3 drives, 55 + 10n per frame):
//   controlword + torque RPDO (4 B) and statusword + position TPDO (6 B), both on every SYNC:
//     55 + 3 * (95 + 115) = 685 bits = 68.5 %   -> over the 60 % budget
//   torque-only RPDO (2 B) with statusword + position TPDO (6 B):  625 bits = 62.5 % -> over
//   torque-only RPDO (2 B) and position-only TPDO (4 B) on SYNC:   565 bits = 56.5 % -> kept
// So the cyclic set is what the controller needs every cycle and nothing more:
//   RPDO1 (type 1):   6071 target torque                  2 bytes
//   TPDO1 (type 1):   6064 position actual                 4 bytes
// and the two words that change only at state transitions go event-driven (type 255):
//   RPDO2 (type 255): 6040 controlword, sent by the master when it changes (and re-sent while a
//                     requested transition is pending, see Cia402Drive)
//   TPDO2 (type 255): 6041 statusword, sent by the drive on change, inhibit time 1 ms, and by
//                     the event timer every 100 ms, so a lost change is repaired within 100 ms
//                     (3 x 75 bits per 100 ms = 0.2 % load). 18xx:05 is CiA 301; that the EPOS4
//                     implements it is unverified: a drive without it fails the configuration
//                     with "sub-index does not exist", never silently.
// Velocity actual (606C) is not mapped: it is derivable from position at 1 kHz (the PID already
// filters its derivative) and another 4-byte TPDO per drive would cost 3 * 40 = 120 more bits
// (68.5 %). Torque actual (6077) is not mapped: in CST the 25 kHz current loop tracks the
// commanded torque, so the command is the estimate; a 2-byte field costs 3 * 20 = 60 bits
// (62.5 %, kTorqueActualCstLayout below). Nor does it fit in a TPDO of its own at a lower rate:
// a 75-bit frame per drive every n SYNCs stays over the budget up to n = 6. So a recording of
// every cycle's actual drive torque cannot come from the cyclic set at 1 Mbit/s with 3 drives.
// One drive's at a time can (the torque probe, with_torque_actual below): that drive's TPDO1
// carries 6064 + 6077 (6 bytes, 115 bits) and the others keep 6064 (95 bits): 585 bits = 58.5 %.
// A periodic excitation run once per drive then records every drive's torque at 1 kHz. The
// master remaps that one TPDO in NMT pre-operational (CiA 301 7.4.7: COB-ID invalid, count 0,
// entries, count, COB-ID valid), while the joint is disabled, and back afterwards.
#pragma once

#include <array>
#include <cstdint>

#include "firmware/canopen/pdo_codec.hpp"

namespace hip::canopen {

inline constexpr std::uint8_t kTransmissionSync = 1;     // on every SYNC (CiA 301 type 1)
inline constexpr std::uint8_t kTransmissionEvent = 255;  // event-driven (device profile)

struct PdoChannel {
  std::uint8_t number = 1;  // 1..4: RPDOn / TPDOn
  std::uint8_t transmission_type = kTransmissionSync;
  std::uint16_t inhibit_100us = 0;  // TPDO only (18xx:03)
  PdoMapping mapping{};
  std::uint16_t event_timer_ms = 0;  // TPDO only (18xx:05): also sent when this long unchanged
  constexpr bool cyclic() const noexcept {
    return transmission_type >= 1 && transmission_type <= 240;
  }
};

inline constexpr std::size_t kMaxPdoChannels = 4;
inline constexpr std::uint16_t kStatuswordEventTimerMs = 100;

struct PdoLayout {
  std::array<PdoChannel, kMaxPdoChannels> rpdo{};
  std::uint8_t rpdo_count = 0;
  std::array<PdoChannel, kMaxPdoChannels> tpdo{};
  std::uint8_t tpdo_count = 0;
};

// The layout the master uses (see the header comment for the budget).
inline constexpr PdoLayout kMinimalCstLayout = [] {
  PdoLayout l{};
  l.rpdo[0] = PdoChannel{1, kTransmissionSync, 0, PdoMapping{{{{od::kTargetTorque, 16}}}, 1}};
  l.rpdo[1] = PdoChannel{2, kTransmissionEvent, 0, PdoMapping{{{{od::kControlword, 16}}}, 1}};
  l.rpdo_count = 2;
  l.tpdo[0] = PdoChannel{1, kTransmissionSync, 0, PdoMapping{{{{od::kPositionActual, 32}}}, 1}};
  l.tpdo[1] = PdoChannel{2, kTransmissionEvent, 10, PdoMapping{{{{od::kStatusword, 16}}}, 1},
                         kStatuswordEventTimerMs};
  l.tpdo_count = 2;
  return l;
}();

// The textbook layout (controlword + torque, statusword + position, all on SYNC): kept so the
// bus-load figures can show why it was rejected.
inline constexpr PdoLayout kTextbookCstLayout = [] {
  PdoLayout l{};
  l.rpdo[0] = PdoChannel{1, kTransmissionSync, 0,
                         PdoMapping{{{{od::kControlword, 16}, {od::kTargetTorque, 16}}}, 2}};
  l.rpdo_count = 1;
  l.tpdo[0] = PdoChannel{1, kTransmissionSync, 0,
                         PdoMapping{{{{od::kStatusword, 16}, {od::kPositionActual, 32}}}, 2}};
  l.tpdo_count = 1;
  return l;
}();

// `base` with 6077 appended to its TPDO1 (the torque probe's mapping; the header says why one
// drive at a time). TPDO1 stays as it is if it has no room for the 2 more bytes.
constexpr PdoLayout with_torque_actual(const PdoLayout& base) noexcept {
  PdoLayout l = base;
  PdoMapping& m = l.tpdo[0].mapping;
  if (l.tpdo_count >= 1 && m.count < kMaxPdoEntries && m.total_bits() + 16 <= 64)
    m.entries[m.count++] = PdoEntry{od::kTorqueActual, 16};
  return l;
}

// Position and torque actual in TPDO1 on every SYNC, the rest as kMinimalCstLayout: what a
// full-rate recording of the drives' torque would need; kept so the bus-load figures show that
// it is over the budget.
inline constexpr PdoLayout kTorqueActualCstLayout = with_torque_actual(kMinimalCstLayout);

}  // namespace hip::canopen
