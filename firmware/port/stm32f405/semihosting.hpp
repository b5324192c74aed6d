// firmware/port/stm32f405/semihosting.hpp: the ARM semihosting calls the emulation images use
// (ARM "Semihosting for AArch32 and AArch64" v3: SYS_OPEN = 0x01, SYS_WRITE0 = 0x04,
// SYS_WRITE = 0x05, SYS_READ = 0x06, SYS_EXIT_EXTENDED = 0x20): the self-test's console and exit,
// and the host files the closed-loop image exchanges its CAN frames through (semihosting_can.hpp).
// Only for images run under a debugger or QEMU (-semihosting-config enable=on): on a board with
// no debugger attached, BKPT 0xAB faults, so the production image never calls these.
#pragma once

#include <cstdint>

namespace hip::port::semihosting {

// Writes a NUL-terminated string to the host's console.
void write0(const char* text) noexcept;

// Opens a host file: mode 0 "r" (binary: 1), 4 "w" (binary: 5). Returns a handle, or -1.
int open(const char* path, std::uint32_t mode) noexcept;
// Whole transfers: false if the host wrote or read fewer bytes (end of file, error).
bool write_all(int handle, const void* data, std::uint32_t bytes) noexcept;
bool read_all(int handle, void* data, std::uint32_t bytes) noexcept;

// Ends the emulation with `code` as the host process's exit status.
[[noreturn]] void exit(int code) noexcept;

}  // namespace hip::port::semihosting
