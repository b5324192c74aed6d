// tests/mcu/mcu_estop_test.cpp: the hardware e-stop input's debounce (estop_debounce.hpp), sample
// by sample at the main loop's 1 kHz: a press is seen after kAssertSamples, a single high sample
// is not, a bouncing release keeps the stop, only a loop closed for kReleaseSamples releases it,
// and an open (broken) wire is a stop for as long as it stays open.
#include <gtest/gtest.h>

#include "firmware/port/stm32f405/estop_debounce.hpp"

namespace hip::port {
namespace {

using D = EstopDebounce;

TEST(McuEstop, APressIsSeenAfterTheAssertSamplesAndASpikeIsNot) {
  D d;
  EXPECT_FALSE(d.update(false));
  EXPECT_FALSE(d.update(true));  // one sample high: noise
  EXPECT_FALSE(d.update(false));
  for (int k = 1; k < D::kAssertSamples; ++k) EXPECT_FALSE(d.update(true)) << k;
  EXPECT_TRUE(d.update(true));  // the kAssertSamples-th consecutive high sample
}

TEST(McuEstop, ABouncingReleaseKeepsTheStop) {
  D d;
  for (int k = 0; k < D::kAssertSamples; ++k) d.update(true);
  ASSERT_TRUE(d.active());
  for (int bounce = 0; bounce < 20; ++bounce) {  // closed for a while, then open for one sample
    for (int k = 0; k < D::kReleaseSamples - 1; ++k) EXPECT_TRUE(d.update(false));
    EXPECT_TRUE(d.update(true));
  }
  for (int k = 0; k < D::kReleaseSamples - 1; ++k) EXPECT_TRUE(d.update(false)) << k;
  EXPECT_FALSE(d.update(false));  // closed for kReleaseSamples in a row: released
}

TEST(McuEstop, ABrokenWireIsAStopForAsLongAsItStaysOpen) {
  D d;
  for (int k = 0; k < 10'000; ++k) d.update(true);  // pulled up: reads high, 10 s
  EXPECT_TRUE(d.active());
}

}  // namespace
}  // namespace hip::port
