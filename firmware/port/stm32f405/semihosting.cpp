// firmware/port/stm32f405/semihosting.cpp: BKPT 0xAB with the operation in r0 and the argument
// (pointer to a parameter block, or a value) in r1, per the ARM semihosting specification v3.
#include "firmware/port/stm32f405/semihosting.hpp"

namespace hip::port::semihosting {
namespace {

std::uint32_t call(std::uint32_t op, const void* arg) noexcept {
  register std::uint32_t r0 asm("r0") = op;
  register const void* r1 asm("r1") = arg;
  asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

constexpr std::uint32_t kSysWrite0 = 0x04;
constexpr std::uint32_t kSysExitExtended = 0x20;
constexpr std::uint32_t kAdpStoppedApplicationExit = 0x20026;

}  // namespace

void write0(const char* text) noexcept { call(kSysWrite0, text); }

void exit(int code) noexcept {
  const std::uint32_t block[2] = {kAdpStoppedApplicationExit, static_cast<std::uint32_t>(code)};
  call(kSysExitExtended, block);
  for (;;) asm volatile("wfi");
}

}  // namespace hip::port::semihosting
