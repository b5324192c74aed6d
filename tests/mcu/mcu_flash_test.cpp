// tests/mcu/mcu_flash_test.cpp: the MCU's parameter storage (flash_param_storage.hpp) on the
// simulated register file (fake_chip.hpp), which QEMU cannot stand in for: the boot erases
// sectors 10 and 11 (not blank), at 32-bit parallelism, and the commits after it only program
// (param_store.hpp); the chip is locked again after each operation; the erase's wait feeds the
// watchdog; an error flag or a flash that does not unlock fails the operation and the next boot
// still loads the last good record.
#include <gtest/gtest.h>

#include "firmware/app/param_service.hpp"
#include "firmware/app/param_store.hpp"
#include "firmware/model/default_parameters.hpp"
#include "firmware/port/stm32f405/flash_param_storage.hpp"
#include "firmware/port/stm32f405/registers.hpp"
#include "tests/mcu/fake_chip.hpp"

namespace hip::port {
namespace {

using test::chip;

model::Parameters<double> with_payload(double kg) {
  model::Parameters<double> p = model::leg_payload_parameters<double>();
  p.payload.mass = kg;
  return p;
}

bool locked() { return (chip().regs[flash::kCr] & flash::kCrLock) != 0; }

TEST(McuFlash, OnlyTheBootErasesAndTheNextBootLoadsTheNewest) {
  test::reset_chip();  // the sectors read 0: not blank
  FlashParamStorage flash;
  app::ParamStore store(flash);
  EXPECT_EQ(app::boot_parameters(&flash, model::default_parameters<double>()).load.kind,
            app::LoadKind::kEmpty);
  EXPECT_EQ(chip().flash_erased, (std::vector<std::uint32_t>{10, 11}));
  for (int k = 1; k <= 3; ++k) {
    ASSERT_EQ(store.store(model::encode_record(with_payload(k))), app::StoreStatus::kOk) << k;
    EXPECT_TRUE(locked());
    const app::BootParameters b = app::boot_parameters(&flash, model::default_parameters<double>());
    ASSERT_EQ(b.load.kind, app::LoadKind::kOk);
    EXPECT_EQ(b.load.slot, 0u);  // appended in sector 10's log
    EXPECT_EQ(model::encode_record(b.params),
              model::encode_record(with_payload(k)));  // every field
  }
  EXPECT_EQ(chip().flash_erased, (std::vector<std::uint32_t>{10, 11}));  // none since the boot
  for (std::uint32_t psize : chip().flash_erase_psize) EXPECT_EQ(psize, flash::kCrPsizeX32);
}

TEST(McuFlash, TheEraseWaitFeedsTheWatchdogWhileBusy) {
  test::reset_chip();
  chip().flash_busy_polls = 5000;
  FlashParamStorage flash;
  chip().clear_counts();
  ASSERT_TRUE(flash.erase(1));
  EXPECT_GE(chip().accesses[iwdg::kKr], 5000u);
  EXPECT_EQ(chip().flash_erased, (std::vector<std::uint32_t>{11}));
  EXPECT_TRUE(locked());
}

TEST(McuFlash, AnErrorFlagOrALockedFlashFailsAndTheOldRecordStays) {
  test::reset_chip();
  FlashParamStorage flash;
  app::ParamStore store(flash);
  (void)app::boot_parameters(&flash, model::default_parameters<double>());  // erases both
  ASSERT_EQ(store.store(model::encode_record(with_payload(1))), app::StoreStatus::kOk);
  chip().flash_error = flash::kSrWrperr;
  EXPECT_EQ(store.store(model::encode_record(with_payload(2))), app::StoreStatus::kProgramFailed);
  EXPECT_TRUE(locked());
  chip().flash_error = 0;
  chip().flash_keys_ignored = true;
  EXPECT_FALSE(flash.erase(1));
  EXPECT_FALSE(flash.program(1, 0, std::array<std::uint8_t, 4>{}));
  chip().flash_keys_ignored = false;
  EXPECT_FALSE(flash.program(1, 2, std::array<std::uint8_t, 4>{}));  // not word aligned
  const app::BootParameters b = app::boot_parameters(&flash, model::default_parameters<double>());
  ASSERT_EQ(b.load.kind, app::LoadKind::kOk);
  EXPECT_EQ(model::encode_record(b.params), model::encode_record(with_payload(1)));
}

}  // namespace
}  // namespace hip::port
