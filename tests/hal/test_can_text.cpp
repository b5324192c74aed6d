// tests/hal/test_can_text.cpp: cansend parsing and candump formatting (can-utils lib.c rules),
// round trips, and one-line errors for bad input.
#include <gtest/gtest.h>

#include "hal/can_text.hpp"

namespace hip::hal {
namespace {

TEST(HalCanText, ParsesCansendExamples) {
  auto r = parse_cansend("123#DEADBEEF");
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.frame.id, 0x123u);
  EXPECT_FALSE(r.frame.extended);
  EXPECT_EQ(r.frame.len, 4);
  EXPECT_EQ(r.frame.data[0], 0xDE);
  EXPECT_EQ(r.frame.data[3], 0xEF);

  r = parse_cansend("1F334455#00");
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_TRUE(r.frame.extended);
  EXPECT_EQ(r.frame.id, 0x1F334455u);
  EXPECT_EQ(r.frame.len, 1);

  r = parse_cansend("123#R");
  ASSERT_TRUE(r.ok);
  EXPECT_TRUE(r.frame.rtr);
  EXPECT_EQ(r.frame.len, 0);
  r = parse_cansend("00000123#R8");
  ASSERT_TRUE(r.ok);
  EXPECT_TRUE(r.frame.rtr && r.frame.extended);
  EXPECT_EQ(r.frame.len, 8);

  r = parse_cansend("7ff#11.22.33");
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.frame.id, 0x7FFu);
  EXPECT_EQ(r.frame.len, 3);
  EXPECT_EQ(r.frame.data[2], 0x33);

  r = parse_cansend("080#");
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.frame.len, 0);
}

TEST(HalCanText, RejectsBadFramesWithOneLine) {
  for (const char* bad :
       {"123", "12#00", "1234#00", "800#00", "G23#00", "123#0", "123#GG", "123#001122334455667788",
        "20000000#00", "123##1DEAD", "123#R9", "123#RX"}) {
    const auto r = parse_cansend(bad);
    EXPECT_FALSE(r.ok) << bad;
    EXPECT_NE(r.error.find(bad), std::string::npos) << r.error;
    EXPECT_EQ(r.error.find('\n'), std::string::npos);
  }
}

TEST(HalCanText, FormatsLikeCandump) {
  CanFrame f;
  f.id = 0x123;
  f.len = 4;
  f.data = {0xDE, 0xAD, 0xBE, 0xEF};
  EXPECT_EQ(format_cansend(f), "123#DEADBEEF");
  EXPECT_EQ(format_candump_log(f, 1'700'000'000'123'456'789, "vcan0"),
            "(1700000000.123456) vcan0 123#DEADBEEF");
  f.id = 0x5;
  f.len = 0;
  EXPECT_EQ(format_cansend(f), "005#");
  f.extended = true;
  f.id = 0x1F334455;
  f.len = 1;
  f.data[0] = 0;
  EXPECT_EQ(format_cansend(f), "1F334455#00");
  f.rtr = true;
  f.len = 3;
  EXPECT_EQ(format_cansend(f), "1F334455#R3");
  f.len = 0;
  EXPECT_EQ(format_cansend(f), "1F334455#R");
  char small[4];
  EXPECT_EQ(format_cansend(f, small), 0u);
}

TEST(HalCanText, RoundTripsEveryShape) {
  for (bool ext : {false, true}) {
    for (bool rtr : {false, true}) {
      for (std::uint8_t len = 0; len <= 8; ++len) {
        CanFrame f;
        f.extended = ext;
        f.rtr = rtr;
        f.id = ext ? 0x1ABCDEF0u + len : 0x700u + len;
        f.len = len;
        if (!rtr) {
          for (std::uint8_t i = 0; i < len; ++i)
            f.data[i] = static_cast<std::uint8_t>(0x11 * i + len);
        }
        const auto line = format_candump_log(f, 1'234'567'890'000'001'000, "can0");
        const auto p = parse_candump_log(line + "\n");
        ASSERT_TRUE(p.ok) << p.error;
        EXPECT_EQ(p.line.channel, "can0");
        EXPECT_EQ(p.line.wall_time, 1'234'567'890'000'001'000);
        EXPECT_EQ(p.line.frame.id, f.id);
        EXPECT_EQ(p.line.frame.extended, ext);
        EXPECT_EQ(p.line.frame.rtr, rtr);
        EXPECT_EQ(p.line.frame.len, len);
        EXPECT_EQ(p.line.frame.data, f.data) << line;
      }
    }
  }
}

TEST(HalCanText, ParsesCandumpLinesWithFlagsAndRejectsGarbage) {
  auto p = parse_candump_log("(1700000000.000001) vcan0 181#0102 R");
  ASSERT_TRUE(p.ok) << p.error;
  EXPECT_EQ(p.line.frame.len, 2);
  for (const char* bad :
       {"", "1700000000.0 vcan0 123#00", "(1700000000.1) vcan0 123#00",
        "(17000x0000.000001) vcan0 123#00", "(1700000000.000001) vcan0", "(1.000001) x 123#0"}) {
    EXPECT_FALSE(parse_candump_log(bad).ok) << bad;
  }
}

}  // namespace
}  // namespace hip::hal
