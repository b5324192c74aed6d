// firmware/port/stm32f405/gpio.hpp: the few GPIO operations the port needs, on the pins a board
// definition names (board.hpp; RM0090 section 8.4 for the registers). Each is a handful of
// register writes and never waits. Levels are set through BSRR before a pin becomes an output, so
// a held pin never glitches to the other level on the way.
#pragma once

#include "firmware/port/stm32f405/board.hpp"

namespace hip::port::gpio {

enum class Pull : std::uint8_t { kNone, kUp };

void enable_clock(GpioPort port) noexcept;
void set_alternate(const AltPin& p, Pull pull) noexcept;  // also: very high speed
void set_output(const Pin& p, Level level) noexcept;      // push-pull, driven to `level` first
void write(const Pin& p, Level level) noexcept;
void set_input(const Pin& p, Pull pull) noexcept;
bool read(const Pin& p) noexcept;

// The board's pins as the image must have them before anything else: the held pins at their
// level, the power stage's pins floating inputs (whatever a previous image left them as), the
// status LED off, the e-stop input pulled up.
void apply_board(const Board& board) noexcept;

// The e-stop input reads active (high: the normally-closed loop is open). False without one.
bool estop_active(const Board& board) noexcept;
void set_status_led(const Board& board, bool on) noexcept;

}  // namespace hip::port::gpio
