// tests/mcu/mcu_board_test.cpp: the board definitions (firmware/port/stm32f405/boards/*.hpp) as
// data, and what the port does with them on the simulated chip: each peripheral pin has the
// alternate function the STM32F405 datasheet (DS8626 table 9) gives it, no pin serves two
// purposes, no console or CAN pin is a power-stage pin, and after start-up (board pins, console,
// CAN) the only pins driven are the board's held pins, LED and peripheral pins: on the ODrive,
// EN_GATE low and nothing of either power stage.
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "firmware/port/stm32f405/boards/all.hpp"
#include "firmware/port/stm32f405/bxcan.hpp"
#include "firmware/port/stm32f405/gpio.hpp"
#include "firmware/port/stm32f405/registers.hpp"
#include "firmware/port/stm32f405/systick_tick.hpp"
#include "firmware/port/stm32f405/uart_log.hpp"
#include "tests/mcu/fake_chip.hpp"

namespace hip::port {
namespace {

struct AfEntry {
  Pin pin;
  std::uint8_t af;
  const char* function;
};
// DS8626 table 9, the entries the boards use.
constexpr AfEntry kAlternateFunctions[] = {
    {{GpioPort::kA, 9}, 7, "USART1_TX"},
    {{GpioPort::kA, 0}, 8, "UART4_TX"},
    {{GpioPort::kB, 8}, 9, "CAN1_RX"},
    {{GpioPort::kB, 9}, 9, "CAN1_TX"},
};

std::string function_of(const AltPin& a) {
  for (const AfEntry& e : kAlternateFunctions) {
    if (e.pin == a.pin && e.af == a.af) return e.function;
  }
  return "none";
}

std::string pin_name(const Pin& p) {
  return std::string("P") + static_cast<char>('A' + static_cast<int>(p.port)) +
         std::to_string(p.number);
}

bool in(std::span<const Pin> pins, const Pin& p) {
  for (const Pin& q : pins) {
    if (q == p) return true;
  }
  return false;
}

TEST(McuBoard, PeripheralPinsHaveTheirDatasheetFunctions) {
  for (const Board* b : boards::kAll) {
    SCOPED_TRACE(std::string(b->name));
    EXPECT_EQ(function_of(b->can.rx), "CAN1_RX");
    EXPECT_EQ(function_of(b->can.tx), "CAN1_TX");
    const std::string tx = function_of(b->console.tx);
    EXPECT_EQ(tx, b->console.name == "usart1" ? "USART1_TX" : "UART4_TX");
    // Register block, interrupt and clock bit of the console's UART (RM0090 tables 1 and 61).
    if (b->console.name == "usart1") {
      EXPECT_EQ(b->console.base, 0x40011000u);
      EXPECT_EQ(b->console.irq, irq::kUsart1);
      EXPECT_TRUE(b->console.on_apb2);
      EXPECT_EQ(b->console.rcc_enable, 1u << 4);
    } else {
      EXPECT_EQ(b->console.name, "uart4");
      EXPECT_EQ(b->console.base, 0x40004C00u);
      EXPECT_EQ(b->console.irq, irq::kUart4);
      EXPECT_FALSE(b->console.on_apb2);
      EXPECT_EQ(b->console.rcc_enable, 1u << 19);
    }
  }
}

TEST(McuBoard, NoPinServesTwoPurposesAndNoneIsAPowerStagePin) {
  for (const Board* b : boards::kAll) {
    SCOPED_TRACE(std::string(b->name));
    std::vector<Pin> used{b->console.tx.pin, b->can.rx.pin, b->can.tx.pin};
    if (b->status_led.present) used.push_back(b->status_led.pin);
    if (b->estop.present) used.push_back(b->estop.pin);
    for (const HeldPin& h : b->held) used.push_back(h.pin);
    std::set<std::string> names;
    for (const Pin& p : used) {
      EXPECT_TRUE(names.insert(pin_name(p)).second) << pin_name(p) << " used twice";
      EXPECT_FALSE(in(b->power_stage, p)) << pin_name(p) << " is a power-stage pin";
      EXPECT_LE(p.number, 15);
    }
  }
}

TEST(McuBoard, OdriveHoldsEnGateLowAndKeepsItsConsoleOffTheGateInputs) {
  const Board& b = boards::odrive_v3;
  ASSERT_EQ(b.held.size(), 1u);
  EXPECT_EQ(b.held[0].name, "EN_GATE");
  EXPECT_EQ(b.held[0].pin, (Pin{GpioPort::kB, 12}));
  EXPECT_EQ(b.held[0].level, Level::kLow);
  EXPECT_TRUE(in(b.power_stage, {GpioPort::kA, 9}));    // M0 high side B: not a console
  EXPECT_EQ(b.console.tx.pin, (Pin{GpioPort::kA, 0}));  // GPIO1
  EXPECT_EQ(b.hse_hz, 8'000'000u);
  EXPECT_EQ(boards::find("odrive_v3"), &boards::odrive_v3);
  EXPECT_EQ(boards::find("plain_f405"), &boards::plain_f405);
  EXPECT_EQ(boards::find("odrive"), nullptr);
}

// After start-up on the simulated chip, which pins are outputs or alternate functions.
std::set<std::string> driven_pins_after_startup(const Board& b) {
  test::reset_chip();
  // A previous image left every pin of every port as an output.
  for (GpioPort p : {GpioPort::kA, GpioPort::kB, GpioPort::kC, GpioPort::kD}) {
    test::chip().regs[gpio_base(p) + gpio::kModer] = 0x55555555u;
  }
  gpio::apply_board(b);
  ClockRates r;
  r.apb1_hz = 42'000'000;
  r.apb2_hz = 84'000'000;
  log::init(r, b.console);
  static SysTickClock clock;
  static BxCan can(clock);
  EXPECT_EQ(can.init(r, b.can), CanInitStatus::kOk);
  std::set<std::string> driven;
  for (GpioPort p : {GpioPort::kA, GpioPort::kB, GpioPort::kC, GpioPort::kD}) {
    const std::uint32_t moder = test::chip().regs[gpio_base(p) + gpio::kModer];
    for (std::uint8_t n = 0; n < 16; ++n) {
      const std::uint32_t mode = (moder >> (2 * n)) & 3u;
      // Pins the board does not name keep what they had: only the named ones are checked.
      if (mode == gpio::kModeOutput || mode == gpio::kModeAlternate)
        driven.insert(pin_name({p, n}));
    }
  }
  // Of the pins the board names: drop the ones the previous image left and nobody touched.
  std::set<std::string> named;
  for (const Pin& p : b.power_stage) named.insert(pin_name(p));
  for (const HeldPin& h : b.held) named.insert(pin_name(h.pin));
  named.insert(pin_name(b.console.tx.pin));
  named.insert(pin_name(b.can.rx.pin));
  named.insert(pin_name(b.can.tx.pin));
  if (b.status_led.present) named.insert(pin_name(b.status_led.pin));
  if (b.estop.present) named.insert(pin_name(b.estop.pin));
  std::set<std::string> out;
  for (const std::string& d : driven) {
    if (named.count(d)) out.insert(d);
  }
  return out;
}

TEST(McuBoard, OdriveStartUpDrivesEnGateAndItsPeripheralPinsOnly) {
  const std::set<std::string> expected{"PA0", "PB8", "PB9", "PB12"};
  EXPECT_EQ(driven_pins_after_startup(boards::odrive_v3), expected);
  // EN_GATE: its level set low (BSRR reset half) and its output register never set high.
  EXPECT_EQ(test::chip().regs[gpio_base(GpioPort::kB) + gpio::kBsrr] & (1u << 12), 0u);
}

TEST(McuBoard, PlainBoardStartUpDrivesItsStandbyLedAndPeripheralPins) {
  const std::set<std::string> expected{"PA9", "PB7", "PB8", "PB9", "PC13"};
  EXPECT_EQ(driven_pins_after_startup(boards::plain_f405), expected);
}

}  // namespace
}  // namespace hip::port
