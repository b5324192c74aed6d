// firmware/app/host_protocol.cpp: the physical-value side of the host protocol codec (scaling,
// sign extension, float32, clamping); the layout itself is the table in host_protocol.hpp.
#include "firmware/app/host_protocol.hpp"

#include "firmware/app/host_frame_check.hpp"

namespace hip::app::host {

// Through the compile-time codec's arithmetic in double (host_protocol.hpp), so the host tools
// and the controller encode alike.
namespace {
Field<double> as_field(const Signal& s) noexcept {
  return Field<double>{s.start_byte, s.bits, s.is_signed, s.is_float, s.scale, s.min, s.max};
}
}  // namespace

double read_physical(const hal::CanFrame& f, const Signal& s) noexcept {
  return read(f, as_field(s));
}

void write_physical(hal::CanFrame& f, const Signal& s, double value) noexcept {
  write(f, as_field(s), value);
}

hal::CanFrame command_frame(Command c, std::uint8_t seq, std::uint16_t arg) noexcept {
  const Message& m = *find_message(id::kCommand);
  hal::CanFrame f = make_frame(m);
  write_raw(f, signal(id::kCommand, "command"), static_cast<std::uint32_t>(c));
  write_raw(f, signal(id::kCommand, "seq"), seq);
  write_raw(f, signal(id::kCommand, "arg"), arg);
  seal(f);
  return f;
}

hal::CanFrame gain_frame(std::uint8_t axis, Gain g, float value, std::uint8_t seq) noexcept {
  hal::CanFrame f = make_frame(*find_message(id::kGain));
  write_raw(f, signal(id::kGain, "axis"), axis);
  write_raw(f, signal(id::kGain, "gain"), static_cast<std::uint32_t>(g));
  write_raw(f, signal(id::kGain, "value"), std::bit_cast<std::uint32_t>(value));
  write_raw(f, signal(id::kGain, "seq"), seq);
  seal(f);
  return f;
}

hal::CanFrame gain_read_frame(std::uint8_t axis, Gain g, GainReadOf what,
                              std::uint8_t seq) noexcept {
  hal::CanFrame f = gain_frame(axis, g, 0.0f, seq);
  write_raw(f, signal(id::kGain, "gain"), gain_read_code(g, what));
  seal(f);  // again: the gain byte changed
  return f;
}

}  // namespace hip::app::host
