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

constexpr std::uint32_t kSysOpen = 0x01;
constexpr std::uint32_t kSysWrite0 = 0x04;
constexpr std::uint32_t kSysWrite = 0x05;
constexpr std::uint32_t kSysRead = 0x06;
constexpr std::uint32_t kSysExitExtended = 0x20;
constexpr std::uint32_t kAdpStoppedApplicationExit = 0x20026;

}  // namespace

void write0(const char* text) noexcept { call(kSysWrite0, text); }

int open(const char* path, std::uint32_t mode) noexcept {
  std::uint32_t len = 0;
  while (path[len] != 0) ++len;
  const std::uint32_t block[3] = {reinterpret_cast<std::uintptr_t>(path), mode, len};
  return static_cast<int>(call(kSysOpen, block));
}

// SYS_WRITE and SYS_READ return the number of bytes NOT transferred; a pipe may transfer part.
namespace {
bool transfer(std::uint32_t op, int handle, std::uintptr_t p, std::uint32_t bytes) noexcept {
  while (bytes > 0) {
    const std::uint32_t block[3] = {static_cast<std::uint32_t>(handle), p, bytes};
    const std::uint32_t left = call(op, block);
    if (left >= bytes) return false;
    p += bytes - left;
    bytes = left;
  }
  return true;
}
}  // namespace

bool write_all(int handle, const void* data, std::uint32_t bytes) noexcept {
  return transfer(kSysWrite, handle, reinterpret_cast<std::uintptr_t>(data), bytes);
}

bool read_all(int handle, void* data, std::uint32_t bytes) noexcept {
  return transfer(kSysRead, handle, reinterpret_cast<std::uintptr_t>(data), bytes);
}

void exit(int code) noexcept {
  const std::uint32_t block[2] = {kAdpStoppedApplicationExit, static_cast<std::uint32_t>(code)};
  call(kSysExitExtended, block);
  for (;;) asm volatile("wfi");
}

}  // namespace hip::port::semihosting
