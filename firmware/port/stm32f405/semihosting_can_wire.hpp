// firmware/port/stm32f405/semihosting_can_wire.hpp: the records the closed-loop emulation image
// and its host bridge (tests/mcu/qemu_bridge.cpp) exchange through two host pipes: the image
// writes an Exchange (its clock, the time the bridge is to bring the drives and plant to, and the
// frames it sent since the last one), the bridge answers with an Exchange of the frames the
// drives (and the scripted host) sent up to then. Little-endian on both sides (Cortex-M4 and
// x86-64), fixed sizes, so the bytes are the structs.
#pragma once

#include <cstdint>

#include "hal/can.hpp"

namespace hip::port::wire {

inline constexpr std::uint32_t kMagic = 0x51504948u;  // "HIPQ"
inline constexpr std::uint32_t kMaxFrames = 64;

struct Frame {
  std::uint32_t id = 0;
  std::uint8_t flags = 0;  // bit 0 extended, bit 1 remote
  std::uint8_t len = 0;
  std::uint8_t pad[2] = {};
  std::uint8_t data[8] = {};
  std::int64_t stamp_ns = 0;
};
static_assert(sizeof(Frame) == 24);

struct Header {
  std::uint32_t magic = kMagic;
  std::uint32_t count = 0;         // frames that follow
  std::int64_t now_ns = 0;         // the sender's clock
  std::int64_t advance_to_ns = 0;  // image -> bridge: bring the drives and plant to this time
};
static_assert(sizeof(Header) == 24);

constexpr Frame to_wire(const hal::CanFrame& f) {
  Frame w;
  w.id = f.id;
  w.flags = static_cast<std::uint8_t>((f.extended ? 1u : 0u) | (f.rtr ? 2u : 0u));
  w.len = f.len;
  for (std::size_t i = 0; i < 8; ++i) w.data[i] = f.data[i];
  w.stamp_ns = f.timestamp;
  return w;
}

constexpr hal::CanFrame from_wire(const Frame& w) {
  hal::CanFrame f;
  f.id = w.id;
  f.extended = (w.flags & 1u) != 0;
  f.rtr = (w.flags & 2u) != 0;
  f.len = w.len > 8 ? 8 : w.len;
  for (std::size_t i = 0; i < 8; ++i) f.data[i] = w.data[i];
  f.timestamp = w.stamp_ns;
  return f;
}

}  // namespace hip::port::wire
