// firmware/port/stm32f405/uart_log.cpp: polled USART1 transmit (RM0090 section 30.3.2: write DR
// when TXE is set). The TXE wait is bounded so a missing or stuck USART cannot hang start-up.
#include "firmware/port/stm32f405/uart_log.hpp"

#include <bit>
#include <cmath>

#include "firmware/port/stm32f405/registers.hpp"

namespace hip::port::log {
namespace {

constexpr std::uintptr_t kUsart = usart::kUsart1;
// One character at 115200 baud is 87 us: 100000 polls is more than that at any clock.
constexpr std::uint32_t kTxePolls = 100'000;

}  // namespace

void init(const ClockRates& rates) noexcept {
  reg(rcc::kAhb1enr) |= rcc::kAhb1GpioA;
  reg(rcc::kApb2enr) |= rcc::kApb2Usart1;
  const std::uintptr_t a = gpio::kPortA;
  reg(a + gpio::kModer) = (reg(a + gpio::kModer) & ~(0x3u << 18)) | (gpio::kModeAlternate << 18);
  reg(a + gpio::kAfrh) = (reg(a + gpio::kAfrh) & ~(0xFu << 4)) | (0x7u << 4);  // PA9 = AF7
  reg(kUsart + usart::kBrr) = usart_brr(rates.apb2_hz, kBaud);
  reg(kUsart + usart::kCr1) = usart::kCr1Ue | usart::kCr1Te;
}

void put(char c) noexcept {
  for (std::uint32_t i = 0; i < kTxePolls && (reg(kUsart + usart::kSr) & usart::kSrTxe) == 0; ++i) {
  }
  reg(kUsart + usart::kDr) = static_cast<std::uint8_t>(c);
}

void put(const char* text) noexcept {
  while (*text) put(*text++);
}

void line(const char* text) noexcept {
  put(text);
  put('\n');
}

void put_u32(std::uint32_t value) noexcept {
  char buf[10];
  int n = 0;
  do {
    buf[n++] = static_cast<char>('0' + value % 10);
    value /= 10;
  } while (value != 0);
  while (n > 0) put(buf[--n]);
}

void put_i32(std::int32_t value) noexcept {
  if (value < 0) {
    put('-');
    put_u32(0u - static_cast<std::uint32_t>(value));
  } else {
    put_u32(static_cast<std::uint32_t>(value));
  }
}

void put_hex(std::uint32_t value) noexcept {
  put("0x");
  for (int shift = 28; shift >= 0; shift -= 4) put("0123456789abcdef"[(value >> shift) & 0xFu]);
}

void put_float_bits(float value) noexcept { put_hex(std::bit_cast<std::uint32_t>(value)); }

void put_fixed(float value, unsigned decimals) noexcept {
  if (!std::isfinite(value)) {
    put(std::isnan(value) ? "nan" : (value > 0 ? "inf" : "-inf"));
    return;
  }
  if (value < 0) {
    put('-');
    value = -value;
  }
  std::uint32_t scale = 1;
  for (unsigned i = 0; i < decimals; ++i) scale *= 10;
  if (value > 4.0e9f / static_cast<float>(scale)) {
    put("big");
    return;
  }
  const auto scaled = static_cast<std::uint32_t>(value * static_cast<float>(scale) + 0.5f);
  put_u32(scaled / scale);
  if (decimals == 0) return;
  put('.');
  std::uint32_t frac = scaled % scale;
  for (std::uint32_t d = scale / 10; d > 0; d /= 10) {
    put(static_cast<char>('0' + frac / d));
    frac %= d;
  }
}

}  // namespace hip::port::log
