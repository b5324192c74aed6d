// firmware/port/stm32f405/uart_log.cpp: the console log's line buffer, ring and TX interrupt
// (RM0090 section 30.3.2 for the transmitter; ARMv7-M section B3.4 for pending the interrupt by
// software). The main loop is the ring's only producer, the TX interrupt its only consumer
// (SpscRing); flush_polled() consumes too, but only once nothing else runs.
#include "firmware/port/stm32f405/uart_log.hpp"

#include <bit>
#include <cmath>

#include "firmware/port/stm32f405/gpio.hpp"
#include "firmware/port/stm32f405/registers.hpp"
#include "firmware/port/stm32f405/spsc_ring.hpp"

namespace hip::port::log {
namespace {

ConsoleUart g_uart{};
bool g_up = false;
SpscRing<char, kRingBytes> g_ring{};
char g_line[kLineBytes];
std::uint32_t g_line_len = 0;
bool g_line_cut = false;
Counters g_counters{};

// One character at 115200 baud is 87 us: 100000 polls is more than that at any clock.
constexpr std::uint32_t kFaultTxePolls = 100'000;

constexpr std::uint32_t kCr1Idle = usart::kCr1Ue | usart::kCr1Te;
constexpr std::uint32_t kCr1Draining = kCr1Idle | usart::kCr1Txeie;

volatile std::uint32_t& uart_reg(std::uintptr_t offset) { return reg(g_uart.base + offset); }

// Starts the drain: TXEIE makes a board's UART interrupt whenever TXE is set; pending the vector
// by software starts it at once where TXE never interrupts (QEMU 7.2's UART model).
void kick() {
  uart_reg(usart::kCr1) = kCr1Draining;
  nvic_set_pending(g_uart.irq);
}

void commit_line() {
  g_line[g_line_len] = '\n';  // put() keeps the last byte for it
  const std::uint32_t n = g_line_len + 1;
  if (g_line_cut) ++g_counters.lines_cut;
  // Only this side adds, so the free space can only grow while the line is pushed.
  if (kRingBytes - g_ring.size() >= n) {
    for (std::uint32_t i = 0; i < n; ++i) g_ring.push(g_line[i]);
    ++g_counters.lines_queued;
    if (g_up) kick();
  } else {
    ++g_counters.lines_dropped;
  }
  g_line_len = 0;
  g_line_cut = false;
}

}  // namespace

void init(const ClockRates& rates, const ConsoleUart& uart) noexcept {
  g_uart = uart;
  gpio::set_alternate(uart.tx, gpio::Pull::kNone);
  if (uart.on_apb2) {
    reg(rcc::kApb2enr) |= uart.rcc_enable;
  } else {
    reg(rcc::kApb1enr) |= uart.rcc_enable;
  }
  uart_reg(usart::kBrr) = usart_brr(uart.on_apb2 ? rates.apb2_hz : rates.apb1_hz, kBaud);
  uart_reg(usart::kCr1) = kCr1Idle;
  nvic_set_priority(uart.irq, kIrqPriority);
  nvic_enable(uart.irq);
  g_up = true;
  if (!g_ring.empty()) kick();
}

void put(char c) noexcept {
  if (c == '\n') {
    commit_line();
    return;
  }
  if (g_line_len < kLineBytes - 1) {
    g_line[g_line_len++] = c;
  } else {
    g_line_cut = true;
  }
}

void put(const char* text) noexcept {
  while (*text) put(*text++);
}

void put(std::string_view text) noexcept {
  for (char c : text) put(c);
}

void line(const char* text) noexcept {
  put(text);
  put('\n');
}

void on_tx_interrupt() noexcept {
  const std::uint32_t start = reg(core::kSysTickCvr);
  ++g_counters.interrupts;
  std::uint32_t sent = 0;
  bool empty = false;
  while (sent < kCharsPerInterrupt && (uart_reg(usart::kSr) & usart::kSrTxe) != 0) {
    char c;
    if (!g_ring.pop(c)) {
      empty = true;
      break;
    }
    uart_reg(usart::kDr) = static_cast<std::uint8_t>(c);
    ++sent;
  }
  g_counters.chars_sent += sent;
  if (empty || g_ring.empty()) {
    uart_reg(usart::kCr1) = kCr1Idle;  // nothing left: TXE would interrupt forever
  } else if (sent == kCharsPerInterrupt) {
    nvic_set_pending(g_uart.irq);  // an instantaneous UART: go on after anything more urgent
  }
  // SysTick counts down and reloads at 0: the span is start - end, plus a reload if it wrapped.
  const std::uint32_t end = reg(core::kSysTickCvr);
  const std::uint32_t reload = reg(core::kSysTickRvr) + 1;
  g_counters.interrupt_counts += start >= end ? start - end : start + reload - end;
}

void flush_polled() noexcept {
  if (g_line_len > 0) commit_line();
  if (!g_up) return;
  uart_reg(usart::kCr1) = kCr1Idle;
  char c;
  while (g_ring.pop(c)) {
    for (std::uint32_t i = 0; i < kFaultTxePolls && (uart_reg(usart::kSr) & usart::kSrTxe) == 0;
         ++i) {
    }
    uart_reg(usart::kDr) = static_cast<std::uint8_t>(c);
  }
}

const Counters& counters() noexcept { return g_counters; }
std::uint32_t queued_bytes() noexcept { return static_cast<std::uint32_t>(g_ring.size()); }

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

// Both console UARTs the boards use share the one drain; the unused vector never fires.
extern "C" void USART1_IRQHandler() { hip::port::log::on_tx_interrupt(); }
extern "C" void UART4_IRQHandler() { hip::port::log::on_tx_interrupt(); }
