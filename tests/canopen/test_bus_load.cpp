// tests/canopen/test_bus_load.cpp: the cyclic bus-load figures (Davis et al. 2007 bound) and the
// 60 % cyclic budget for 3 drives at 1 kHz, 1 Mbit/s.
#include <gtest/gtest.h>

#include <array>
#include <string_view>

#include "firmware/canopen/bus_load.hpp"
#include "firmware/canopen/canopen_master.hpp"

namespace hip::canopen {
namespace {

TEST(CanopenBusLoad, FrameBitsMatchTheFactsTable) {
  constexpr std::array<std::uint32_t, 5> n{0, 2, 4, 6, 8};
  constexpr std::array<std::uint32_t, 5> nominal{47, 63, 79, 95, 111};
  constexpr std::array<std::uint32_t, 5> worst{55, 75, 95, 115, 135};
  for (std::size_t i = 0; i < n.size(); ++i) {
    EXPECT_EQ(frame_bits_nominal(n[i]), nominal[i]);
    EXPECT_EQ(frame_bits_worst(n[i]), worst[i]);
  }
}

TEST(CanopenBusLoad, FactsExampleIs745Bits) {
  // SYNC + 3 x (4-byte RPDO + 8-byte TPDO) = 745 us at 1 Mbit/s (docs/epos4-facts.md section 8).
  PdoLayout l{};
  l.rpdo[0] =
      PdoChannel{1, 1, 0, PdoMapping{{{{od::kControlword, 16}, {od::kTargetTorque, 16}}}, 2}};
  l.rpdo_count = 1;
  l.tpdo[0] =
      PdoChannel{1, 1, 0, PdoMapping{{{{od::kPositionActual, 32}, {od::kVelocityActual, 32}}}, 2}};
  l.tpdo_count = 1;
  const BusLoad b = cyclic_bus_load({1'000'000, 1000, 3, l});
  EXPECT_DOUBLE_EQ(b.worst_bits, 745);
  EXPECT_DOUBLE_EQ(b.worst_pct, 74.5);
}

TEST(CanopenBusLoad, ChosenLayoutFitsTheBudget) {
  constexpr BusLoad b = cyclic_bus_load({1'000'000, 1000, 3, kMinimalCstLayout});
  static_assert(b.worst_pct <= kCyclicLoadBudgetPct, "cyclic PDO set over the 60 % budget");
  EXPECT_DOUBLE_EQ(b.worst_bits, 55 + 3 * (75 + 95));
  EXPECT_DOUBLE_EQ(b.nominal_bits, 47 + 3 * (63 + 79));
  EXPECT_DOUBLE_EQ(b.worst_pct, 56.5);
  EXPECT_DOUBLE_EQ(b.nominal_pct, 47.3);
  EXPECT_DOUBLE_EQ(b.frames, 7);
}

// The bit budget by hand: SYNC 55 + 3 x (RPDO1 2 bytes: 55 + 20, TPDO1 4 bytes: 55 + 40) = 565 bits
// worst case; one 8-byte host frame 55 + 80 = 135 more: 700 bits, 1 us each in a 1000 us period.
TEST(CanopenBusLoad, WithHostTrafficAddsOneEightByteFramePerPeriod) {
  constexpr BusLoad b = cyclic_bus_load({1'000'000, 1000, 3, kMinimalCstLayout, 1});
  static_assert(b.with_host_pct <= kWithHostLoadBudgetPct,
                "cyclic + host traffic over the 70 % budget");
  EXPECT_DOUBLE_EQ(b.host_bits, 55 + 10 * 8);
  EXPECT_DOUBLE_EQ(b.with_host_bits, 55 + 3 * (75 + 95) + 135);
  EXPECT_DOUBLE_EQ(b.with_host_pct, 70.0);
  const BusLoad none = cyclic_bus_load({1'000'000, 1000, 3, kMinimalCstLayout, 0});
  EXPECT_DOUBLE_EQ(none.with_host_pct, none.worst_pct);
  const BusLoad slow = cyclic_bus_load({500'000, 2000, 3, kMinimalCstLayout, 2});
  EXPECT_DOUBLE_EQ(slow.with_host_pct, 100.0 * (565 + 270) / 1000);
}

TEST(CanopenBusLoad, TextbookLayoutIsOverBudget) {
  const BusLoad b = cyclic_bus_load({1'000'000, 1000, 3, kTextbookCstLayout});
  EXPECT_DOUBLE_EQ(b.worst_bits, 685);
  EXPECT_GT(b.worst_pct, kCyclicLoadBudgetPct);
}

// The drives' torque actual (6077) on every SYNC, or in a TPDO of its own every n-th SYNC:
// both over the cyclic budget (pdo_layout.hpp), the second up to n = 6.
TEST(CanopenBusLoad, TorqueActualOnTheCyclicSetIsOverBudget) {
  const BusLoad b = cyclic_bus_load({1'000'000, 1000, 3, kTorqueActualCstLayout});
  EXPECT_DOUBLE_EQ(b.worst_bits, 625);
  EXPECT_DOUBLE_EQ(b.worst_pct, 62.5);
  EXPECT_GT(b.worst_pct, kCyclicLoadBudgetPct);
  for (std::uint8_t n = 1; n <= 8; ++n) {
    PdoLayout l = kMinimalCstLayout;
    l.tpdo[l.tpdo_count++] = PdoChannel{3, n, 0, PdoMapping{{{{od::kTorqueActual, 16}}}, 1}};
    const BusLoad t = cyclic_bus_load({1'000'000, 1000, 3, l});
    EXPECT_NEAR(t.worst_bits, 565 + 3 * 75.0 / n, 1e-9);
    EXPECT_EQ(t.worst_pct > kCyclicLoadBudgetPct, n <= 6) << "every " << int{n} << " SYNCs";
  }
}

TEST(CanopenBusLoad, ScalesWithBitrateDrivesAndPeriod) {
  const BusLoad a = cyclic_bus_load({500'000, 1000, 3, kMinimalCstLayout});
  EXPECT_DOUBLE_EQ(a.worst_pct, 113.0);
  const BusLoad b = cyclic_bus_load({1'000'000, 2000, 3, kMinimalCstLayout});
  EXPECT_DOUBLE_EQ(b.worst_pct, 28.25);
  const BusLoad c = cyclic_bus_load({1'000'000, 1000, 8, kMinimalCstLayout});
  EXPECT_DOUBLE_EQ(c.worst_bits, 55 + 8 * 170);
}

TEST(CanopenBusLoad, EventPdosAreNotCyclicAndTypeNCountsOneNth) {
  PdoLayout l{};
  l.tpdo[0] = PdoChannel{1, 255, 10, PdoMapping{{{{od::kStatusword, 16}}}, 1}};
  l.tpdo[1] = PdoChannel{2, 4, 0, PdoMapping{{{{od::kPositionActual, 32}}}, 1}};
  l.tpdo_count = 2;
  const BusLoad b = cyclic_bus_load({1'000'000, 1000, 1, l});
  EXPECT_DOUBLE_EQ(b.worst_bits, 55 + 95.0 / 4);
}

TEST(CanopenBusLoad, StartupLineNamesTheFigures) {
  const BusLoadInput in{};
  const BusLoad b = cyclic_bus_load(in);
  std::array<char, 256> buf{};
  const std::size_t n = format_bus_load(in, b, buf);
  const std::string_view s(buf.data(), n);
  EXPECT_NE(s.find("cyclic worst case 565 bits (56.5 %, budget 60 %: ok"), std::string_view::npos)
      << s;
  EXPECT_NE(s.find("nominal 473 bits, 47.3 %"), std::string_view::npos) << s;
  EXPECT_NE(s.find("with host traffic 700 bits (70.0 %, budget 70 %: ok)"), std::string_view::npos)
      << s;
  std::array<char, 8> small{};
  EXPECT_EQ(format_bus_load(in, b, small), 7u);
  EXPECT_EQ(small[7], '\0');
}

// The one builder of the input: the master configuration's drive count and PDO layout, the
// caller's period (ns to the input's us) and bit rate, and its host frames.
TEST(CanopenBusLoad, InputFromTheMasterConfigurationAndTheCallersTiming) {
  MasterConfig m{};
  m.drive_count = 2;
  m.drive_params.layout.tpdo_count = 1;  // the position TPDO alone
  const BusLoadInput in = bus_load_input(m, 500'000, 2'000'000, 3);
  EXPECT_EQ(in.bitrate, 500'000u);
  EXPECT_EQ(in.period_us, 2000u);
  EXPECT_EQ(in.drives, 2u);
  EXPECT_EQ(in.host_frames, 3u);
  EXPECT_EQ(in.layout.tpdo_count, 1u);
  EXPECT_EQ(in.layout.rpdo_count, m.drive_params.layout.rpdo_count);
  // 2 ms at 500 kbit/s is 1000 bit times; the defaults are the figures of the start-up line.
  EXPECT_DOUBLE_EQ(cyclic_bus_load(in).period_bits, 1000.0);
  const BusLoadInput d = bus_load_input(MasterConfig{}, 1'000'000, 1'000'000, 1);
  EXPECT_DOUBLE_EQ(cyclic_bus_load(d).worst_pct, 56.5);
  EXPECT_DOUBLE_EQ(cyclic_bus_load(d).with_host_pct, 70.0);
}

}  // namespace
}  // namespace hip::canopen
