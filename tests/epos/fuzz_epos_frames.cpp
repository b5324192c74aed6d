// tests/epos/fuzz_epos_frames.cpp: libFuzzer target for the emulator's frame handling: the SDO
// server (every command specifier, segmented state, aborts), the PDO decoder (RPDOs of any
// length, after arbitrary remapping over SDO), NMT and SYNC. The input is a sequence of frames:
//   byte 0: selector (low 2 bits: SDO / RPDO / NMT-SYNC / step; bits 2..5: DLC or RPDO number)
//   then DLC data bytes.
// Invariants checked on every frame: SDO answers are 8-byte frames on 0x580+ID with a known
// server command specifier, the statusword decodes to a CiA 402 state, and the drive never sends
// more than a bounded number of frames per input frame.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "firmware/canopen/cia402.hpp"
#include "sim/epos/epos4_drive.hpp"

namespace {

using namespace hip;

void check(bool ok) {
  if (!ok) std::abort();
}

bool known_server_command(std::uint8_t cs) {
  if (cs == 0x80 || cs == 0x60 || cs == 0x41 || cs == 0x43 || cs == 0x47 || cs == 0x4B ||
      cs == 0x4F)
    return true;
  if ((cs & 0xEF) == 0x20) return true;  // download segment response
  return (cs & 0xE0) == 0x00;            // upload segment response
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  sim::epos::FrameQueue out;
  sim::epos::Epos4Drive drive(1, out);
  hal::Nanos now = 0;
  drive.power_on(now);
  sim::MotorFeedback fb;
  std::size_t pos = 0;
  while (pos < size) {
    const std::uint8_t sel = data[pos++];
    const std::size_t want = (sel >> 2) & 0x0F;
    const std::size_t len = want > 8 ? 8 : want;
    hal::CanFrame f;
    f.len = static_cast<std::uint8_t>(len);
    for (std::size_t i = 0; i < len && pos < size; ++i) f.data[i] = data[pos++];
    switch (sel & 0x03) {
      case 0:
        f.id = 0x601;
        break;
      case 1:
        f.id = 0x201 + 0x100u * ((sel >> 6) & 0x03);
        break;
      case 2:
        f.id = (sel & 0x40) ? 0x080 : 0x000;
        break;
      default:
        now += 100'000;
        fb.encoder_counts += static_cast<std::int32_t>(sel) - 128;
        drive.step(now, 100'000, fb);
        continue;
    }
    if ((sel & 0x83) == 0x82) f.len = 2, f.data[1] = (f.data[1] & 1);  // NMT aimed at us or all
    out.frames.clear();
    drive.on_frame(f, now);
    check(out.frames.size() <= 8);
    for (const hal::CanFrame& o : out.frames) {
      if (o.id == 0x581) {
        check(o.len == 8);
        check(known_server_command(o.data[0]));
      }
      check(o.valid());
    }
    check(canopen::cia402::decode_state(drive.statusword()) != canopen::cia402::State::kUnknown);
  }
  return 0;
}
