// firmware/port/stm32f405/registers.hpp: the STM32F405 and Cortex-M4 registers this port touches,
// as addresses and bit positions (ST RM0090 rev 19, ARM DDI 0403 ARMv7-M ARM). Only what the port
// uses: RCC, FLASH, PWR, GPIO, USART, IWDG, bxCAN, SysTick, NVIC, SCB, DWT.
// Written by hand: ST's CMSIS device headers are not packaged for Debian, and this small set keeps
// the port free of vendor macros.
#pragma once

#include <cstdint>

namespace hip::port {

#if defined(HIP_PORT_HOST_REGISTERS)
// Host tests (tests/mcu/mcu_cycle_waits_test.cpp) compile the port's drivers against a simulated
// chip: they define reg(), which sees every register access, and wait_for_interrupt(), which runs
// the next simulated interrupt.
volatile std::uint32_t& reg(std::uintptr_t address) noexcept;
void wait_for_interrupt() noexcept;
#else
inline volatile std::uint32_t& reg(std::uintptr_t address) noexcept {
  return *reinterpret_cast<volatile std::uint32_t*>(address);
}
// Sleeps until an interrupt is pending (ARMv7-M section B1.5.19).
inline void wait_for_interrupt() noexcept { asm volatile("wfi"); }
#endif

// ---- RCC (RM0090 section 7.3)
namespace rcc {
inline constexpr std::uintptr_t kBase = 0x40023800u;
inline constexpr std::uintptr_t kCr = kBase + 0x00;
inline constexpr std::uintptr_t kPllcfgr = kBase + 0x04;
inline constexpr std::uintptr_t kCfgr = kBase + 0x08;
inline constexpr std::uintptr_t kAhb1enr = kBase + 0x30;
inline constexpr std::uintptr_t kApb1enr = kBase + 0x40;
inline constexpr std::uintptr_t kApb2enr = kBase + 0x44;
inline constexpr std::uint32_t kCrHsion = 1u << 0, kCrHsirdy = 1u << 1;
inline constexpr std::uint32_t kCrHseon = 1u << 16, kCrHserdy = 1u << 17;
inline constexpr std::uint32_t kCrPllon = 1u << 24, kCrPllrdy = 1u << 25;
inline constexpr std::uint32_t kPllcfgrSrcHse = 1u << 22;
inline constexpr std::uint32_t kCfgrSwMask = 0x3u, kCfgrSwHsi = 0x0u, kCfgrSwPll = 0x2u;
inline constexpr std::uint32_t kCfgrSwsShift = 2;
inline constexpr std::uint32_t kCfgrPpre1Shift = 10, kCfgrPpre2Shift = 13, kCfgrHpreShift = 4;
inline constexpr std::uint32_t kAhb1GpioA = 1u << 0, kAhb1GpioB = 1u << 1;
inline constexpr std::uint32_t kApb1Can1 = 1u << 25, kApb1Pwr = 1u << 28;
inline constexpr std::uint32_t kApb2Usart1 = 1u << 4;
}  // namespace rcc

// ---- FLASH interface (RM0090 section 3.9)
namespace flash {
inline constexpr std::uintptr_t kAcr = 0x40023C00u;
inline constexpr std::uint32_t kAcrLatencyMask = 0x7u;
inline constexpr std::uint32_t kAcrPrften = 1u << 8, kAcrIcen = 1u << 9, kAcrDcen = 1u << 10;
// Program/erase (RM0090 sections 3.5 and 3.9.3-3.9.5; used by flash_param_storage.cpp).
inline constexpr std::uintptr_t kKeyr = 0x40023C04u, kSr = 0x40023C0Cu, kCr = 0x40023C10u;
inline constexpr std::uint32_t kKey1 = 0x45670123u, kKey2 = 0xCDEF89ABu;
inline constexpr std::uint32_t kSrEop = 1u << 0, kSrOperr = 1u << 1, kSrWrperr = 1u << 4,
                               kSrPgaerr = 1u << 5, kSrPgperr = 1u << 6, kSrPgserr = 1u << 7,
                               kSrBsy = 1u << 16;
inline constexpr std::uint32_t kSrErrors = kSrOperr | kSrWrperr | kSrPgaerr | kSrPgperr | kSrPgserr;
inline constexpr std::uint32_t kCrPg = 1u << 0, kCrSer = 1u << 1, kCrSnbShift = 3,
                               kCrPsizeShift = 8, kCrStrt = 1u << 16, kCrLock = 1u << 31;
inline constexpr std::uint32_t kCrPsizeX32 = 2u
                                             << kCrPsizeShift;  // 32-bit parallelism: VDD 2.7-3.6 V
}  // namespace flash

// ---- PWR (RM0090 section 5.4): voltage scale 1 is needed above 144 MHz.
namespace pwr {
inline constexpr std::uintptr_t kCr = 0x40007000u;
inline constexpr std::uint32_t kCrVos = 1u << 14;
}  // namespace pwr

// ---- GPIO (RM0090 section 8.4)
namespace gpio {
inline constexpr std::uintptr_t kPortA = 0x40020000u;
inline constexpr std::uintptr_t kPortB = 0x40020400u;
inline constexpr std::uintptr_t kModer = 0x00, kOspeedr = 0x08, kPupdr = 0x0C, kIdr = 0x10,
                                kBsrr = 0x18, kAfrl = 0x20, kAfrh = 0x24;
inline constexpr std::uint32_t kModeInput = 0x0u, kModeOutput = 0x1u, kModeAlternate = 0x2u;
inline constexpr std::uint32_t kPullNone = 0x0u, kPullUp = 0x1u;
}  // namespace gpio

// ---- USART (RM0090 section 30.6)
namespace usart {
inline constexpr std::uintptr_t kUsart1 = 0x40011000u;
inline constexpr std::uintptr_t kSr = 0x00, kDr = 0x04, kBrr = 0x08, kCr1 = 0x0C;
inline constexpr std::uint32_t kSrTxe = 1u << 7;
inline constexpr std::uint32_t kCr1Ue = 1u << 13, kCr1Te = 1u << 3, kCr1Txeie = 1u << 7;
}  // namespace usart

// ---- IWDG (RM0090 section 21.4)
namespace iwdg {
inline constexpr std::uintptr_t kBase = 0x40003000u;
inline constexpr std::uintptr_t kKr = kBase + 0x00, kPr = kBase + 0x04, kRlr = kBase + 0x08,
                                kSr = kBase + 0x0C;
inline constexpr std::uint32_t kKeyUnlock = 0x5555u, kKeyFeed = 0xAAAAu, kKeyStart = 0xCCCCu;
inline constexpr std::uint32_t kSrPvu = 1u << 0, kSrRvu = 1u << 1;
}  // namespace iwdg

// ---- bxCAN (RM0090 section 32.9)
namespace can {
inline constexpr std::uintptr_t kCan1 = 0x40006400u;
inline constexpr std::uintptr_t kMcr = 0x000, kMsr = 0x004, kTsr = 0x008, kRf0r = 0x00C,
                                kRf1r = 0x010, kIer = 0x014, kEsr = 0x018, kBtr = 0x01C;
// TX mailbox m at 0x180 + 0x10 m; RX FIFO f at 0x1B0 + 0x10 f.
inline constexpr std::uintptr_t tx_mailbox(unsigned m) { return 0x180u + 0x10u * m; }
inline constexpr std::uintptr_t rx_fifo(unsigned f) { return 0x1B0u + 0x10u * f; }
inline constexpr std::uintptr_t kIr = 0x0, kDtr = 0x4, kDlr = 0x8, kDhr = 0xC;
inline constexpr std::uintptr_t kFmr = 0x200, kFm1r = 0x204, kFs1r = 0x20C, kFfa1r = 0x214,
                                kFa1r = 0x21C;
inline constexpr std::uintptr_t filter_reg(unsigned bank, unsigned r) {
  return 0x240u + 8u * bank + 4u * r;
}
inline constexpr std::uint32_t kMcrInrq = 1u << 0, kMcrSleep = 1u << 1, kMcrTxfp = 1u << 2,
                               kMcrAbom = 1u << 6, kMcrReset = 1u << 15;
inline constexpr std::uint32_t kMsrInak = 1u << 0;
inline constexpr std::uint32_t kTsrRqcp0 = 1u << 0, kTsrRqcp1 = 1u << 8, kTsrRqcp2 = 1u << 16;
inline constexpr std::uint32_t kTsrTme0 = 1u << 26;  // TME1, TME2 follow
inline constexpr std::uint32_t kRfrFmpMask = 0x3u, kRfrFovr = 1u << 4, kRfrRfom = 1u << 5;
inline constexpr std::uint32_t kIerTmeie = 1u << 0, kIerFmpie0 = 1u << 1, kIerFmpie1 = 1u << 4,
                               kIerEwgie = 1u << 8, kIerEpvie = 1u << 9, kIerBofie = 1u << 10,
                               kIerErrie = 1u << 15;
inline constexpr std::uint32_t kEsrEwgf = 1u << 0, kEsrEpvf = 1u << 1, kEsrBoff = 1u << 2;
inline constexpr std::uint32_t kTirTxrq = 1u << 0;
inline constexpr std::uint32_t kFmrFinit = 1u << 0;
inline constexpr std::uint32_t kMsrErri = 1u << 2;
}  // namespace can

// ---- Cortex-M4 core peripherals (ARMv7-M ARM B3)
namespace core {
inline constexpr std::uintptr_t kSysTickCsr = 0xE000E010u, kSysTickRvr = 0xE000E014u,
                                kSysTickCvr = 0xE000E018u;
inline constexpr std::uint32_t kSysTickEnable = 1u << 0, kSysTickTickint = 1u << 1,
                               kSysTickClkCpu = 1u << 2, kSysTickCountflag = 1u << 16;
inline constexpr std::uintptr_t kNvicIser = 0xE000E100u, kNvicIspr = 0xE000E200u,
                                kNvicIpr = 0xE000E400u;
inline constexpr std::uintptr_t kScbIcsr = 0xE000ED04u;
inline constexpr std::uint32_t kIcsrPendstset = 1u << 26;
inline constexpr std::uintptr_t kScbVtor = 0xE000ED08u, kScbShpr3 = 0xE000ED20u,
                                kScbCpacr = 0xE000ED88u, kScbCfsr = 0xE000ED28u,
                                kScbHfsr = 0xE000ED2Cu, kScbMmfar = 0xE000ED34u,
                                kScbBfar = 0xE000ED38u;
inline constexpr std::uintptr_t kDemcr = 0xE000EDFCu, kDwtCtrl = 0xE0001000u,
                                kDwtCyccnt = 0xE0001004u;
inline constexpr std::uint32_t kDemcrTrcena = 1u << 24, kDwtCtrlCyccntena = 1u << 0;
}  // namespace core

// STM32F405 interrupt numbers (RM0090 table 61) for the CAN1 and console vectors.
namespace irq {
inline constexpr unsigned kCan1Tx = 19, kCan1Rx0 = 20, kCan1Rx1 = 21, kCan1Sce = 22;
inline constexpr unsigned kUsart1 = 37, kUart4 = 52;
}  // namespace irq

inline void nvic_enable(unsigned irq) noexcept {
  reg(core::kNvicIser + 4u * (irq / 32u)) = 1u << (irq % 32u);
}
inline void nvic_set_pending(unsigned irq) noexcept {
  reg(core::kNvicIspr + 4u * (irq / 32u)) = 1u << (irq % 32u);
}
// 4 priority bits on the STM32F4 (upper nibble of each byte); lower number = more urgent.
// Word access (IPR is word-accessible, ARMv7-M section B3.4.9) so that every register access of the
// port goes through reg().
inline void nvic_set_priority(unsigned irq, unsigned prio) noexcept {
  volatile std::uint32_t& ipr = reg(core::kNvicIpr + 4u * (irq / 4u));
  const unsigned shift = 8u * (irq % 4u);
  ipr = (ipr & ~(0xFFu << shift)) | ((prio << 4) << shift);
}

}  // namespace hip::port
