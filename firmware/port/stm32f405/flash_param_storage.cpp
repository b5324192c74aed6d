// firmware/port/stm32f405/flash_param_storage.cpp: see flash_param_storage.hpp (RM0090
// section 3.5).
#include "firmware/port/stm32f405/flash_param_storage.hpp"

#include "firmware/port/stm32f405/registers.hpp"

// The erase's start and wait run from SRAM (.ramfunc: placed in .data by stm32f405.ld, copied to
// SRAM by the start-up code): a fetch from flash would stall for the whole erase.
#if defined(HIP_PORT_HOST_REGISTERS)
#define HIP_RAMFUNC
#else
#define HIP_RAMFUNC __attribute__((section(".ramfunc"), noinline, long_call))
#endif

namespace hip::port {
namespace {

inline void mask_interrupts() noexcept {
#if !defined(HIP_PORT_HOST_REGISTERS)
  asm volatile("cpsid i" ::: "memory");
#endif
}
inline void unmask_interrupts() noexcept {
#if !defined(HIP_PORT_HOST_REGISTERS)
  asm volatile("cpsie i" ::: "memory");
#endif
}

// Starts the operation CR describes and waits for BSY to clear, feeding the watchdog; returns SR.
// Everything it touches is a register: no call into flash.
HIP_RAMFUNC std::uint32_t start_and_wait(std::uint32_t cr) noexcept {
  reg(flash::kCr) = cr | flash::kCrStrt;
  std::uint32_t sr;
  while (((sr = reg(flash::kSr)) & flash::kSrBsy) != 0) reg(iwdg::kKr) = iwdg::kKeyFeed;
  return sr;
}

// Program operations are short (16 us a word, DS8626 table 43): their wait may run from flash.
std::uint32_t wait_ready() noexcept {
  std::uint32_t sr;
  while (((sr = reg(flash::kSr)) & flash::kSrBsy) != 0) {
  }
  return sr;
}

}  // namespace

bool FlashParamStorage::unlock() noexcept {
  (void)wait_ready();
  if ((reg(flash::kCr) & flash::kCrLock) != 0) {
    reg(flash::kKeyr) = flash::kKey1;
    reg(flash::kKeyr) = flash::kKey2;
  }
  reg(flash::kSr) =
      flash::kSrErrors | flash::kSrEop;  // rc_w1: clears what an earlier operation left
  return (reg(flash::kCr) & flash::kCrLock) == 0;
}

void FlashParamStorage::lock() noexcept { reg(flash::kCr) = flash::kCrLock; }

bool FlashParamStorage::read(std::size_t slot, std::size_t offset,
                             std::span<std::uint8_t> out) noexcept {
  if (slot >= kSlots || offset > kParamSectorBytes || out.size() > kParamSectorBytes - offset)
    return false;
  const std::uintptr_t base = kParamSectorAddress[slot] + offset;
  for (std::size_t i = 0; i < out.size(); ++i) {
    const std::uintptr_t a = base + i;
    out[i] = static_cast<std::uint8_t>(reg(a & ~std::uintptr_t{3}) >> (8 * (a & 3)));
  }
  return true;
}

bool FlashParamStorage::erase(std::size_t slot) noexcept {
  if (slot >= kSlots || !unlock()) return false;
  const std::uint32_t cr =
      flash::kCrPsizeX32 | flash::kCrSer | kParamSectors[slot] << flash::kCrSnbShift;
  reg(flash::kCr) = cr;
  mask_interrupts();
  last_sr_ = start_and_wait(cr);
  unmask_interrupts();
  lock();
  return (last_sr_ & flash::kSrErrors) == 0;
}

bool FlashParamStorage::program(std::size_t slot, std::size_t offset,
                                std::span<const std::uint8_t> data) noexcept {
  if (slot >= kSlots || offset % 4 != 0 || data.size() % 4 != 0 || offset > kParamSectorBytes ||
      data.size() > kParamSectorBytes - offset || !unlock())
    return false;
  reg(flash::kCr) = flash::kCrPsizeX32 | flash::kCrPg;
  bool ok = true;
  for (std::size_t i = 0; i < data.size() && ok; i += 4) {
    const std::uint32_t w = std::uint32_t{data[i]} | std::uint32_t{data[i + 1]} << 8 |
                            std::uint32_t{data[i + 2]} << 16 | std::uint32_t{data[i + 3]} << 24;
    reg(kParamSectorAddress[slot] + offset + i) = w;
    last_sr_ = wait_ready();
    ok = (last_sr_ & flash::kSrErrors) == 0;
  }
  lock();
  return ok;
}

}  // namespace hip::port
