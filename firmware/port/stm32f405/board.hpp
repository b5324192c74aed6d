// firmware/port/stm32f405/board.hpp: what a board is to the port, as data: the crystal, the pins
// of CAN1 and of the console UART, the status LED, the e-stop input, the pins that must be held
// at a safe level from reset on (a gate driver's enable), and the pins of a power stage that the
// image must never drive. One constexpr Board per board (boards/*.hpp); the image is built for
// one of them (firmware/port/stm32f405/CMakeLists.txt, HIP_MCU_BOARDS), and the port's drivers
// take their pins from it. Pin functions: STM32F405 datasheet DS8626 table 9 (alternate functions);
// interrupt numbers: RM0090 table 61.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace hip::port {

enum class GpioPort : std::uint8_t { kA = 0, kB, kC, kD };

struct Pin {
  GpioPort port = GpioPort::kA;
  std::uint8_t number = 0;  // 0..15
  friend constexpr bool operator==(const Pin&, const Pin&) = default;
};

// A pin given to a peripheral (MODER = alternate function `af`).
struct AltPin {
  Pin pin{};
  std::uint8_t af = 0;
};

// The console: a USART or UART transmitter, TX only, drained by its interrupt (uart_log.hpp).
struct ConsoleUart {
  std::string_view name;         // "usart1", "uart4"
  std::uintptr_t base = 0;       // register block
  unsigned irq = 0;              // its NVIC interrupt
  bool on_apb2 = false;          // clocked from APB2 (USART1, USART6) or APB1 (the others)
  std::uint32_t rcc_enable = 0;  // its bit in RCC_APB2ENR or RCC_APB1ENR
  AltPin tx{};
};

struct CanPins {
  AltPin rx{}, tx{};
};

enum class Level : std::uint8_t { kLow, kHigh };

// An output driven to `level` before anything else runs and never changed by the image.
struct HeldPin {
  std::string_view name;
  Pin pin{};
  Level level = Level::kLow;
};

struct LedPin {
  bool present = false;
  Pin pin{};
  bool active_low = false;
};

// The e-stop input: a normally-closed switch to ground with the pin pulled up, so a pressed
// button and a broken wire both read high (active). `present = false`: no e-stop on the board.
struct EstopInput {
  bool present = false;
  Pin pin{};
};

struct Board {
  std::string_view name;  // as given to HIP_MCU_BOARDS and `scripts/hip flash --board`
  std::string_view description;
  std::uint32_t hse_hz = 8'000'000;
  std::uint32_t flash_origin = 0x08000000u;  // where the image is written (RM0090 section 2.3)
  std::uint32_t flash_bytes = 1024u * 1024u;
  std::uint32_t sram_origin = 0x20000000u;  // SRAM1 + SRAM2
  std::uint32_t sram_bytes = 128u * 1024u;
  bool usb_dfu = false;  // reachable by the ROM bootloader's USB DFU (dfu-util)
  ConsoleUart console{};
  CanPins can{};
  LedPin status_led{};
  EstopInput estop{};
  std::span<const HeldPin> held{};     // driven from reset on, at their level
  std::span<const Pin> power_stage{};  // never driven: left as floating inputs
};

// The register block of a GPIO port (RM0090 section 2.3: 0x40020000 + 0x400 per port) and its
// clock-enable bit in RCC_AHB1ENR.
constexpr std::uintptr_t gpio_base(GpioPort p) {
  return 0x40020000u + 0x400u * static_cast<unsigned>(p);
}
constexpr std::uint32_t gpio_clock_bit(GpioPort p) { return 1u << static_cast<unsigned>(p); }

}  // namespace hip::port
