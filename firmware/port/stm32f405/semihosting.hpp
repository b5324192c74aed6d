// firmware/port/stm32f405/semihosting.hpp: the two ARM semihosting calls the self-test image uses
// (ARM "Semihosting for AArch32 and AArch64" v3: SYS_WRITE0 = 0x04, SYS_EXIT_EXTENDED = 0x20).
// Only for images run under a debugger or QEMU (-semihosting-config enable=on): on a board with
// no debugger attached, BKPT 0xAB faults, so the production image never calls these.
#pragma once

#include <cstdint>

namespace hip::port::semihosting {

// Writes a NUL-terminated string to the host's console.
void write0(const char* text) noexcept;

// Ends the emulation with `code` as the host process's exit status.
[[noreturn]] void exit(int code) noexcept;

}  // namespace hip::port::semihosting
