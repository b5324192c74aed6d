// firmware/port/stm32f405/boards/plain_f405.hpp: a plain STM32F405RG board with an 8 MHz crystal
// and a 3.3 V CAN transceiver (TJA1051T/3, SN65HVD230 or alike) on CAN1 PB8 (RX) / PB9 (TX): the
// second board, so that the board really is data. Console USART1 TX on PA9 (AF7; also the UART
// QEMU's netduinoplus2 connects to its first -serial), status LED on PC13 (active low, as on most
// such boards), e-stop input on PB0, and the transceiver's standby/silent pin (TJA1051 S,
// SN65HVD230 Rs) on PB7 held low: normal mode. No power stage. USB DFU through the ROM bootloader
// (BOOT0 high) when the board wires PA11/PA12 to a USB socket.
#pragma once

#include <array>

#include "firmware/port/stm32f405/board.hpp"

namespace hip::port::boards {

inline constexpr std::array<HeldPin, 1> kPlainF405Held{{
    {"CAN_STANDBY", {GpioPort::kB, 7}, Level::kLow},
}};

inline constexpr Board plain_f405{
    .name = "plain_f405",
    .description =
        "STM32F405RG + CAN transceiver: CAN1 PB8/PB9, console USART1 TX on PA9, LED PC13",
    .hse_hz = 8'000'000,
    .usb_dfu = true,
    .console = {"usart1", 0x40011000u, 37, true, 1u << 4, {{GpioPort::kA, 9}, 7}},
    .can = {{{GpioPort::kB, 8}, 9}, {{GpioPort::kB, 9}, 9}},
    .status_led = {true, {GpioPort::kC, 13}, true},
    .estop = {true, {GpioPort::kB, 0}},
    .held = kPlainF405Held,
    .power_stage = {},
};

}  // namespace hip::port::boards
