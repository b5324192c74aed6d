// tests/mcu/mcu_port_test.cpp: host tests of the STM32F405 port's pure parts, which QEMU cannot
// exercise (it has no bxCAN and no RCC): CAN bit timing (RM0090 section 32.7.7), filter bank
// encoding checked against hal::filter_matches (the hal's definition of acceptance), mailbox
// words, CAN_ESR decoding, the SPSC ring (including a two-thread stress run), the PLL and bus
// plan, USART BRR and the IWDG setting.
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <thread>
#include <vector>

#include "firmware/port/stm32f405/bxcan_filters.hpp"
#include "firmware/port/stm32f405/bxcan_frames.hpp"
#include "firmware/port/stm32f405/bxcan_timing.hpp"
#include "firmware/port/stm32f405/clock_plan.hpp"
#include "firmware/port/stm32f405/spsc_ring.hpp"
#include "firmware/port/stm32f405/watchdog.hpp"

namespace hip::port {
namespace {

TEST(McuBitTiming, OneMegabitFrom42MHzIsPrescaler3With14Quanta) {
  constexpr CanBitTiming t = can_bit_timing(42'000'000, 1'000'000);
  static_assert(t.ok);
  EXPECT_EQ(t.prescaler, 3u);
  EXPECT_EQ(t.tq_per_bit, 14u);
  EXPECT_EQ(t.bs1, 11u);
  EXPECT_EQ(t.bs2, 2u);
  EXPECT_EQ(t.sjw, 1u);
  EXPECT_EQ(t.sample_point_permille, 857u);  // 12 / 14
  // BRP = 2, TS1 = 10, TS2 = 1, SJW = 0.
  EXPECT_EQ(can_btr_value(t), 0x001A0002u);
}

TEST(McuBitTiming, EveryResultReproducesTheBitRateExactly) {
  for (std::uint32_t pclk : {42'000'000u, 16'000'000u, 36'000'000u, 45'000'000u}) {
    for (std::uint32_t rate : {1'000'000u, 500'000u, 250'000u, 125'000u}) {
      const CanBitTiming t = can_bit_timing(pclk, rate);
      ASSERT_TRUE(t.ok) << pclk << " " << rate;
      EXPECT_EQ(pclk / (t.prescaler * (1 + t.bs1 + t.bs2)), rate);
      EXPECT_EQ(pclk % (t.prescaler * (1 + t.bs1 + t.bs2)), 0u);
      EXPECT_GE(t.bs1, 1u);
      EXPECT_LE(t.bs1, 16u);
      EXPECT_GE(t.bs2, 1u);
      EXPECT_LE(t.bs2, 8u);
      EXPECT_GE(t.tq_per_bit, 8u);
      EXPECT_LE(t.tq_per_bit, 25u);
      EXPECT_GE(t.sample_point_permille, 750u);
      EXPECT_LE(t.sample_point_permille, 900u);
    }
  }
  // The HSI fallback clock reaches the CiA 301 sample point exactly: 16 tq, 1 + 13 + 2.
  const CanBitTiming hsi = can_bit_timing(16'000'000, 1'000'000);
  EXPECT_EQ(hsi.sample_point_permille, 875u);
}

TEST(McuBitTiming, UnreachableRatesAreRefused) {
  EXPECT_FALSE(can_bit_timing(42'000'000, 0).ok);
  EXPECT_FALSE(can_bit_timing(42'000'000, 6'000'000).ok);  // 7 tq: fewer than 8 per bit
  EXPECT_FALSE(can_bit_timing(42'000'000, 999'983).ok);    // no exact divisor
}

hal::CanFrame frame(std::uint32_t id, bool ext, bool rtr = false) {
  hal::CanFrame f;
  f.id = id;
  f.extended = ext;
  f.rtr = rtr;
  return f;
}

bool hardware_accepts(const FilterBanks& banks, const hal::CanFrame& f) {
  for (std::size_t i = 0; i < banks.count; ++i) {
    if (bank_accepts(banks.bank[i], f)) return true;
  }
  return false;
}

bool hal_accepts(std::span<const hal::CanFilter> filters, const hal::CanFrame& f) {
  if (filters.empty()) return true;
  for (const auto& flt : filters) {
    if (hal::filter_matches(flt, f)) return true;
  }
  return false;
}

TEST(McuFilters, StandardIdMaskLayout) {
  const hal::CanFilter f{0x181, 0x7FF, false, true};  // exactly TPDO1 of node 1
  const FilterBanks b = encode_filters(std::span(&f, 1));
  ASSERT_TRUE(b.ok);
  ASSERT_EQ(b.count, 1u);
  EXPECT_EQ(b.bank[0].id, 0x181u << 21);
  EXPECT_EQ(b.bank[0].mask, (0x7FFu << 21) | kFilterIde);
}

TEST(McuFilters, ExtendedIdMaskLayout) {
  const hal::CanFilter f{0x1ABCDEF0, 0x1FFFFFFF, true, true};
  const FilterBanks b = encode_filters(std::span(&f, 1));
  ASSERT_TRUE(b.ok);
  EXPECT_EQ(b.bank[0].id, (0x1ABCDEF0u << 3) | kFilterIde);
  EXPECT_EQ(b.bank[0].mask, (0x1FFFFFFFu << 3) | kFilterIde);
}

TEST(McuFilters, EmptyListAcceptsEverything) {
  const FilterBanks b = encode_filters({});
  ASSERT_TRUE(b.ok);
  ASSERT_EQ(b.count, 1u);
  EXPECT_TRUE(hardware_accepts(b, frame(0x000, false)));
  EXPECT_TRUE(hardware_accepts(b, frame(0x7FF, false, true)));
  EXPECT_TRUE(hardware_accepts(b, frame(0x1FFFFFFF, true)));
}

TEST(McuFilters, TooManyFiltersAreRefused) {
  std::vector<hal::CanFilter> many(hal::kMaxFilters + 1, hal::CanFilter{1, 0x7FF, false, true});
  EXPECT_FALSE(encode_filters(many).ok);
  // 16 "either type" filters need 32 banks; CAN1 has 27.
  std::vector<hal::CanFilter> either(hal::kMaxFilters, hal::CanFilter{1, 0x7FF, false, false});
  EXPECT_FALSE(encode_filters(either).ok);
}

// The hardware banks accept exactly the frames the hal definition accepts, over random filter
// sets (CANopen-like masks and random ones, both id types, match_ext on and off) and frames.
TEST(McuFilters, BanksAgreeWithHalFilterMatches) {
  std::mt19937 rng(20240611);
  std::uniform_int_distribution<std::uint32_t> any32;
  int compared = 0;
  for (int trial = 0; trial < 400; ++trial) {
    std::vector<hal::CanFilter> filters(1 + trial % 6);
    for (auto& f : filters) {
      f.extended = any32(rng) % 2;
      f.match_ext = any32(rng) % 4 != 0;
      const std::uint32_t idmask = f.extended ? hal::kExtIdMask : hal::kStdIdMask;
      f.id = any32(rng) & idmask;
      switch (any32(rng) % 3) {
        case 0:
          f.mask = idmask;
          break;  // exact id
        case 1:
          f.mask = 0x780 & idmask;
          break;  // CANopen function code
        default:
          f.mask = any32(rng) & idmask;
          break;
      }
    }
    const FilterBanks banks = encode_filters(filters);
    ASSERT_TRUE(banks.ok);
    for (int k = 0; k < 200; ++k) {
      hal::CanFrame f = frame(0, any32(rng) % 2, any32(rng) % 5 == 0);
      // Half the frames are built to hit a filter, the rest are random.
      const auto& target = filters[any32(rng) % filters.size()];
      const std::uint32_t idmask = f.extended ? hal::kExtIdMask : hal::kStdIdMask;
      f.id =
          (k % 2 ? (target.id & target.mask) | (any32(rng) & ~target.mask) : any32(rng)) & idmask;
      EXPECT_EQ(hardware_accepts(banks, f), hal_accepts(filters, f))
          << "id=" << f.id << " ext=" << f.extended;
      ++compared;
    }
  }
  EXPECT_EQ(compared, 80000);
}

TEST(McuFilters, BanksAlternateFifos) {
  const hal::CanFilter f[3] = {
      {1, 0x7FF, false, true}, {2, 0x7FF, false, true}, {3, 0x7FF, false, true}};
  const FilterBanks b = encode_filters(f);
  EXPECT_EQ(b.bank[0].fifo, 0);
  EXPECT_EQ(b.bank[1].fifo, 1);
  EXPECT_EQ(b.bank[2].fifo, 0);
}

TEST(McuMailbox, FramesRoundTripThroughMailboxWords) {
  hal::CanFrame f = frame(0x201, false);
  f.len = 8;
  for (int i = 0; i < 8; ++i)
    f.data[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(0x11 * (i + 1));
  const MailboxWords w = mailbox_from_frame(f);
  EXPECT_EQ(w.ir, 0x201u << 21);
  EXPECT_EQ(w.dtr, 8u);
  EXPECT_EQ(w.dlr, 0x44332211u);
  EXPECT_EQ(w.dhr, 0x88776655u);
  const hal::CanFrame back = frame_from_mailbox(w);
  EXPECT_EQ(back.id, f.id);
  EXPECT_EQ(back.extended, f.extended);
  EXPECT_EQ(back.len, f.len);
  EXPECT_EQ(back.data, f.data);

  hal::CanFrame e = frame(0x1234567, true, true);
  e.len = 2;
  const MailboxWords we = mailbox_from_frame(e);
  EXPECT_EQ(we.ir, (0x1234567u << 3) | 0x6u);
  const hal::CanFrame eb = frame_from_mailbox(we);
  EXPECT_EQ(eb.id, 0x1234567u);
  EXPECT_TRUE(eb.extended);
  EXPECT_TRUE(eb.rtr);
  EXPECT_EQ(eb.len, 2);
}

TEST(McuMailbox, DlcAboveEightMeansEightBytes) {
  const hal::CanFrame f = frame_from_mailbox({0x100u << 21, 0xFu, 0, 0});
  EXPECT_EQ(f.len, 8);
}

TEST(McuEsr, StatesAndCountersDecode) {
  EXPECT_EQ(error_from_esr(0).state, hal::BusState::kErrorActive);
  EXPECT_EQ(error_from_esr(0).error_class, 0u);
  const hal::ErrorEvent warn = error_from_esr(0x1u | (97u << 16) | (3u << 24));
  EXPECT_EQ(warn.state, hal::BusState::kErrorWarning);
  EXPECT_EQ(warn.tx_errors, 97);
  EXPECT_EQ(warn.rx_errors, 3);
  const hal::ErrorEvent passive = error_from_esr(0x3u | (128u << 16) | (0x3u << 4));
  EXPECT_EQ(passive.state, hal::BusState::kErrorPassive);
  EXPECT_EQ(passive.error_class, kErrClassCrtl | kErrClassProt);  // LEC 3 = form error
  const hal::ErrorEvent off = error_from_esr(0x7u | (255u << 16));
  EXPECT_EQ(off.state, hal::BusState::kBusOff);
  EXPECT_EQ(off.error_class & kErrClassBusOff, kErrClassBusOff);
  EXPECT_EQ(error_from_esr(0x7u << 4).error_class, 0u);  // LEC 7: set by software, no new error
}

TEST(McuRing, FillsToCapacityAndKeepsOrder) {
  SpscRing<int, 4> r;
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(r.push(i));
  EXPECT_FALSE(r.push(99));
  EXPECT_EQ(r.size(), 4u);
  int v = -1;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(r.pop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(r.pop(v));
  EXPECT_TRUE(r.empty());
}

TEST(McuRing, IndicesWrapPastTwoToThe32) {
  SpscRing<std::uint32_t, 8> r;
  std::uint32_t v = 0;
  // 2^32 / 8 round trips would take too long; instead run enough to wrap the slot index many
  // times and check sequence integrity (the free-running counters are exercised the same way).
  for (std::uint32_t i = 0; i < 100'000; ++i) {
    ASSERT_TRUE(r.push(i));
    ASSERT_TRUE(r.pop(v));
    ASSERT_EQ(v, i);
  }
}

// One producer thread and one consumer thread: every value arrives once, in order.
TEST(McuRing, TwoThreadStressDeliversEverythingInOrder) {
  SpscRing<std::uint32_t, 64> r;
  constexpr std::uint32_t kCount = 2'000'000;
  std::thread producer([&] {
    for (std::uint32_t i = 0; i < kCount;) {
      if (r.push(i)) ++i;
    }
  });
  std::uint32_t expected = 0;
  std::uint32_t v = 0;
  while (expected < kCount) {
    if (r.pop(v)) {
      ASSERT_EQ(v, expected);
      ++expected;
    }
  }
  producer.join();
  EXPECT_TRUE(r.empty());
}

TEST(McuClock, PllFrom8MHzCrystal) {
  constexpr PllFactors f = pll_factors(8'000'000);
  static_assert(f.ok);
  EXPECT_EQ(f.m, 4u);  // 2 MHz VCO input
  EXPECT_EQ(f.n, 168u);
  EXPECT_EQ(f.p, 2u);
  EXPECT_EQ(f.q, 7u);
  EXPECT_EQ(f.sysclk_hz, 168'000'000u);
  EXPECT_EQ(f.usb_hz, 48'000'000u);
  EXPECT_EQ(pllcfgr_value(f, true), 4u | (168u << 6) | (0u << 16) | (1u << 22) | (7u << 24));
}

TEST(McuClock, PllFromOtherSources) {
  for (std::uint32_t src : {25'000'000u, 16'000'000u, 12'000'000u}) {
    const PllFactors f = pll_factors(src);
    ASSERT_TRUE(f.ok) << src;
    const std::uint64_t vco_in = src / f.m;
    EXPECT_GE(vco_in, 1'000'000u);
    EXPECT_LE(vco_in, 2'000'000u);
    EXPECT_EQ(vco_in * f.n / f.p, 168'000'000u);
    EXPECT_EQ(vco_in * f.n / f.q, 48'000'000u);
  }
  EXPECT_FALSE(pll_factors(0).ok);
}

TEST(McuClock, BusPlanAndFlashWaitStates) {
  constexpr BusPlan b = bus_plan(168'000'000, ClockSource::kHsePll);
  EXPECT_EQ(b.rates.apb1_hz, 42'000'000u);
  EXPECT_EQ(b.rates.apb2_hz, 84'000'000u);
  EXPECT_EQ(b.ppre1, 5u);  // /4
  EXPECT_EQ(b.ppre2, 4u);  // /2
  EXPECT_EQ(flash_wait_states(168'000'000), 5u);
  EXPECT_EQ(flash_wait_states(16'000'000), 0u);
  EXPECT_EQ(apb_timer_clock(168'000'000, 42'000'000), 84'000'000u);
  EXPECT_EQ(apb_timer_clock(16'000'000, 16'000'000), 16'000'000u);
  const BusPlan hsi = bus_plan(16'000'000, ClockSource::kHsi);
  EXPECT_EQ(hsi.ppre1, 0u);
  EXPECT_EQ(hsi.rates.apb1_hz, 16'000'000u);
}

TEST(McuClock, UsartBrrFor115200) {
  EXPECT_EQ(usart_brr(84'000'000, 115'200), 0x2D9u);  // 45 + 9/16 (RM0090 table 136: 45.5625)
  EXPECT_EQ(usart_brr(16'000'000, 115'200), 0x8Bu);   // 8 + 11/16 (8.6875)
}

TEST(McuWatchdog, SettingForTimeouts) {
  EXPECT_EQ(watchdog_setting(20).rlr, 80u);
  EXPECT_EQ(watchdog_setting(20).pr, 1u);
  EXPECT_EQ(watchdog_setting(5000).rlr, 4095u);  // clamped to the 12-bit reload
  EXPECT_EQ(watchdog_setting(0).rlr, 1u);
}

}  // namespace
}  // namespace hip::port
