// firmware/port/stm32f405/gpio.cpp: GPIO mode, pull, speed, alternate function and level writes
// (RM0090 sections 8.4.1-8.4.10).
#include "firmware/port/stm32f405/gpio.hpp"

#include "firmware/port/stm32f405/registers.hpp"

namespace hip::port::gpio {
namespace {

volatile std::uint32_t& port_reg(const Pin& p, std::uintptr_t offset) {
  return reg(gpio_base(p.port) + offset);
}

// A 2-bit field per pin (MODER, OSPEEDR, PUPDR).
void set_field2(const Pin& p, std::uintptr_t offset, std::uint32_t value) {
  const unsigned shift = 2u * p.number;
  port_reg(p, offset) = (port_reg(p, offset) & ~(0x3u << shift)) | (value << shift);
}

}  // namespace

void enable_clock(GpioPort port) noexcept { reg(rcc::kAhb1enr) |= gpio_clock_bit(port); }

void set_alternate(const AltPin& a, Pull pull) noexcept {
  enable_clock(a.pin.port);
  const std::uintptr_t afr = a.pin.number < 8 ? gpio::kAfrl : gpio::kAfrh;
  const unsigned shift = 4u * (a.pin.number % 8u);
  port_reg(a.pin, afr) = (port_reg(a.pin, afr) & ~(0xFu << shift)) | (std::uint32_t{a.af} << shift);
  set_field2(a.pin, gpio::kOspeedr, 0x3u);
  set_field2(a.pin, gpio::kPupdr, pull == Pull::kUp ? gpio::kPullUp : gpio::kPullNone);
  set_field2(a.pin, gpio::kModer, gpio::kModeAlternate);
}

void write(const Pin& p, Level level) noexcept {
  // BSRR: the low half sets, the high half resets, in one write nothing else can tear.
  port_reg(p, gpio::kBsrr) = level == Level::kHigh ? (1u << p.number) : (1u << (p.number + 16u));
}

void set_output(const Pin& p, Level level) noexcept {
  enable_clock(p.port);
  write(p, level);
  set_field2(p, gpio::kPupdr, gpio::kPullNone);
  set_field2(p, gpio::kModer, gpio::kModeOutput);
}

void set_input(const Pin& p, Pull pull) noexcept {
  enable_clock(p.port);
  set_field2(p, gpio::kPupdr, pull == Pull::kUp ? gpio::kPullUp : gpio::kPullNone);
  set_field2(p, gpio::kModer, gpio::kModeInput);
}

bool read(const Pin& p) noexcept { return (port_reg(p, gpio::kIdr) >> p.number) & 1u; }

void apply_board(const Board& board) noexcept {
  for (const HeldPin& h : board.held) set_output(h.pin, h.level);
  for (const Pin& p : board.power_stage) set_input(p, Pull::kNone);
  if (board.status_led.present)
    set_output(board.status_led.pin, board.status_led.active_low ? Level::kHigh : Level::kLow);
  if (board.estop.present) set_input(board.estop.pin, Pull::kUp);
}

bool estop_active(const Board& board) noexcept {
  return board.estop.present && read(board.estop.pin);
}

void set_status_led(const Board& board, bool on) noexcept {
  if (!board.status_led.present) return;
  write(board.status_led.pin, on != board.status_led.active_low ? Level::kHigh : Level::kLow);
}

}  // namespace hip::port::gpio
