// firmware/port/stm32f405/bxcan_timing.hpp: CAN bit timing for the bxCAN from its APB1 clock
// (RM0090 section 32.7.7, ISO 11898-1 section 11.3). A bit is 1 + BS1 + BS2 time quanta of
// (BRP + 1) / f_APB1 each; the sample point sits after 1 + BS1 quanta. CiA 301 recommends a
// sample point of 87.5 % at 1 Mbit/s; with 42 MHz the closest reachable is 85.7 % (prescaler 3,
// 14 tq = 1 + 11 + 2). Pure constexpr arithmetic, unit-tested on the host.
#pragma once

#include <cstdint>

namespace hip::port {

struct CanBitTiming {
  bool ok = false;
  std::uint32_t prescaler = 0;   // BRP + 1, 1..1024
  std::uint32_t bs1 = 0;         // time segment 1 in tq, 1..16 (propagation + phase 1)
  std::uint32_t bs2 = 0;         // time segment 2 in tq, 1..8
  std::uint32_t sjw = 0;         // resynchronisation jump width in tq, 1..4 (<= bs2)
  std::uint32_t tq_per_bit = 0;  // 1 + bs1 + bs2
  std::uint32_t sample_point_permille = 0;
  std::uint32_t bitrate = 0;  // exact bit rate reached (only exact rates are accepted)
};

// Searches every prescaler whose quantum divides the bit exactly with 8..25 tq per bit and keeps
// the one whose sample point is closest to the target; ties go to more quanta per bit (finer
// resynchronisation). SJW = 1 tq (what the bxCAN resets to, enough for a crystal-clocked bus).
constexpr CanBitTiming can_bit_timing(std::uint32_t pclk_hz, std::uint32_t bitrate,
                                      std::uint32_t target_sample_permille = 875) {
  CanBitTiming best{};
  std::uint32_t best_err = ~0u;
  if (bitrate == 0) return best;
  for (std::uint32_t presc = 1; presc <= 1024; ++presc) {
    const std::uint64_t per_bit = std::uint64_t{presc} * bitrate;
    if (pclk_hz % per_bit != 0) continue;
    const auto tq = static_cast<std::uint32_t>(pclk_hz / per_bit);
    if (tq < 8 || tq > 25) continue;
    for (std::uint32_t bs2 = 1; bs2 <= 8; ++bs2) {
      const std::uint32_t bs1 = tq - 1 - bs2;
      if (bs1 < 1 || bs1 > 16) continue;
      const std::uint32_t sp = (1000 * (1 + bs1) + tq / 2) / tq;
      const std::uint32_t err =
          sp > target_sample_permille ? sp - target_sample_permille : target_sample_permille - sp;
      if (err < best_err || (err == best_err && tq > best.tq_per_bit)) {
        best_err = err;
        best = {true, presc, bs1, bs2, 1, tq, sp, bitrate};
      }
    }
  }
  return best;
}

// CAN_BTR value (normal mode: no loop-back, no silent): SJW[25:24], TS2[22:20], TS1[19:16],
// BRP[9:0], each field holding the value minus one.
constexpr std::uint32_t can_btr_value(const CanBitTiming& t) {
  return ((t.sjw - 1) << 24) | ((t.bs2 - 1) << 20) | ((t.bs1 - 1) << 16) | (t.prescaler - 1);
}

}  // namespace hip::port
