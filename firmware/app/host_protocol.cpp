// firmware/app/host_protocol.cpp: the physical-value side of the host protocol codec (scaling,
// sign extension, float32, clamping); the layout itself is the table in host_protocol.hpp.
#include "firmware/app/host_protocol.hpp"

#include <bit>
#include <cmath>

namespace hip::app::host {

double read_physical(const hal::CanFrame& f, const Signal& s) noexcept {
  const std::uint32_t raw = read_raw(f, s);
  if (s.is_float) return static_cast<double>(std::bit_cast<float>(raw));
  if (s.is_signed) {
    const std::uint32_t sign = 1u << (s.bits - 1);
    const std::int64_t v = (raw & sign) ? static_cast<std::int64_t>(raw) - (std::int64_t{1} << s.bits)
                                        : static_cast<std::int64_t>(raw);
    return static_cast<double>(v) * s.scale;
  }
  return static_cast<double>(raw) * s.scale;
}

void write_physical(hal::CanFrame& f, const Signal& s, double value) noexcept {
  if (!(value >= s.min)) value = s.min;  // also maps NaN to the minimum
  if (value > s.max) value = s.max;
  if (s.is_float) {
    write_raw(f, s, std::bit_cast<std::uint32_t>(static_cast<float>(value)));
    return;
  }
  const double steps = std::nearbyint(value / s.scale);
  if (s.is_signed) {
    const std::int64_t v = static_cast<std::int64_t>(steps);
    write_raw(f, s, static_cast<std::uint32_t>(v & ((std::int64_t{1} << s.bits) - 1)));
  } else {
    write_raw(f, s, static_cast<std::uint32_t>(steps));
  }
}

hal::CanFrame command_frame(Command c, std::uint8_t seq, std::uint16_t arg) noexcept {
  const Message& m = *find_message(id::kCommand);
  hal::CanFrame f = make_frame(m);
  write_raw(f, *find_signal(m, "command"), static_cast<std::uint32_t>(c));
  write_raw(f, *find_signal(m, "seq"), seq);
  write_raw(f, *find_signal(m, "arg"), arg);
  return f;
}

}  // namespace hip::app::host
