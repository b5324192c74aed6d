// firmware/port/stm32f405/startup.hpp: what the reset handler leaves behind for the image: the
// stack bounds (for the high-water mark) and the hook a fault ends in.
#pragma once

#include <cstdint>

namespace hip::port {

inline constexpr std::uint32_t kStackPaint = 0xA5A5A5A5u;

// Bytes of the main stack ever used: the stack is painted at reset, and the deepest overwritten
// word marks the high-water mark (a measurement, unlike the static .su figures).
std::uint32_t stack_high_water_bytes() noexcept;
std::uint32_t stack_size_bytes() noexcept;
// Paints the free part of the stack again (below the caller's frame), so that the high-water mark
// from then on measures what runs after.
void repaint_stack() noexcept;

}  // namespace hip::port

// The image's entry point, called by the reset handler once memory and the FPU are ready.
extern "C" int hip_image_main();

// Called after a fault has been logged. The default waits for the watchdog to reset the chip; the
// self-test image ends the emulation instead. Defined weak in startup.cpp.
extern "C" [[noreturn]] void hip_port_halt(int code);
