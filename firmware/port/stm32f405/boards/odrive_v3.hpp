// firmware/port/stm32f405/boards/odrive_v3.hpp: the ODrive v3.x (v3.5/v3.6, 24 V) as the port's
// board. Its pin map is ODrive's own (Firmware/Board/v3/Inc/main.h and Src/gpio.c, can.c in
// odriverobotics/ODrive): CAN1 on PB8/PB9 (to the on-board transceiver and the CAN header), an
// 8 MHz crystal, and a DRV8301 gate driver per motor whose EN_GATE (PB12) enables both power
// stages. PA8-PA10, PB13-PB15, PC6-PC8, PA7/PB0/PB1 are the six-step gate inputs of M0 and M1,
// PB10/PB11 the brake resistor's FETs, PC13/PC14 the DRV8301s' SPI chip selects: this image
// drives none of them, and holds EN_GATE low so both gate drivers stay in shutdown whatever the
// gate inputs float to. PA9 (M0 high side B) is therefore no console: the console is UART4 TX on
// PA0, ODrive's GPIO1 header pin (its documented UART TX, AF8). GPIO4 (PA3) is the e-stop input.
// The board has no status LED on a GPIO. DFU: the DFU switch (or BOOT0) starts the ROM
// bootloader on the micro-USB port.
#pragma once

#include <array>

#include "firmware/port/stm32f405/board.hpp"

namespace hip::port::boards {

inline constexpr std::array<HeldPin, 1> kOdriveV3Held{{
    {"EN_GATE", {GpioPort::kB, 12}, Level::kLow},
}};

inline constexpr std::array<Pin, 16> kOdriveV3PowerStage{{
    {GpioPort::kA, 8},
    {GpioPort::kA, 9},
    {GpioPort::kA, 10},  // M0 high side A, B, C
    {GpioPort::kB, 13},
    {GpioPort::kB, 14},
    {GpioPort::kB, 15},  // M0 low side A, B, C
    {GpioPort::kC, 6},
    {GpioPort::kC, 7},
    {GpioPort::kC, 8},  // M1 high side A, B, C
    {GpioPort::kA, 7},
    {GpioPort::kB, 0},
    {GpioPort::kB, 1},  // M1 low side A, B, C
    {GpioPort::kB, 10},
    {GpioPort::kB, 11},  // brake resistor low, high
    {GpioPort::kC, 13},
    {GpioPort::kC, 14},  // DRV8301 M0, M1 SPI nCS
}};

inline constexpr Board odrive_v3{
    .name = "odrive_v3",
    .description =
        "ODrive v3.x (24 V): CAN1 PB8/PB9, console UART4 TX on PA0 (GPIO1), EN_GATE PB12 low",
    .hse_hz = 8'000'000,
    .usb_dfu = true,
    .console = {"uart4", 0x40004C00u, 52, false, 1u << 19, {{GpioPort::kA, 0}, 8}},
    .can = {{{GpioPort::kB, 8}, 9}, {{GpioPort::kB, 9}, 9}},
    .status_led = {},
    .estop = {true, {GpioPort::kA, 3}},
    .held = kOdriveV3Held,
    .power_stage = kOdriveV3PowerStage,
};

}  // namespace hip::port::boards
