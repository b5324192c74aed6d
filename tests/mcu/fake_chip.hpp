// tests/mcu/fake_chip.hpp: a simulated STM32F405 register file for host tests of the port's
// drivers, which are compiled with HIP_PORT_HOST_REGISTERS so that their reg() and
// wait_for_interrupt() come from here (firmware/port/stm32f405/registers.hpp). Every reg() call
// is counted per address, which is how a test sees a loop that polls a flag. The peripherals
// behave just enough for the drivers: bxCAN's INAK follows INRQ (so init succeeds), and the
// flags a driver might wait for are held where the test puts them (TXE, the TX mailboxes'
// TME, the IWDG's update flags). Writes to a USART's DR are collected in order. WFI runs the
// interrupts pended in the NVIC, then the SysTick interrupt, i.e. one tick passes.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <unordered_map>
#include <vector>

namespace hip::test {

struct FakeChip {
  std::unordered_map<std::uintptr_t, std::uint32_t> regs;
  std::unordered_map<std::uintptr_t, std::uint32_t> accesses;
  bool txe = true;  // USART SR.TXE
  bool can_mailboxes_free = false;
  std::string uart_out;  // what was written to the console UART's DR
  std::uintptr_t uart_dr = 0;
  bool uart_dr_written = false;
  // The flash interface (RM0090 section 3.5): KEY1 then KEY2 in KEYR clear CR.LOCK; an operation
  // started with CR.STRT (sector erase) keeps SR.BSY for `flash_busy_polls` reads of SR, then
  // erases the sector SNB names to 0xFF (if CR was unlocked) and reports `flash_error` in SR; a
  // program operation (CR.PG, a word written to flash) is done at once and reports `flash_error`.
  int flash_busy_polls = 0;
  std::uint32_t flash_error = 0;
  bool flash_keys_ignored = false;
  std::vector<std::uint32_t> flash_erased;       // sector numbers, in order
  std::vector<std::uint32_t> flash_erase_psize;  // CR.PSIZE at each erase
  int flash_busy_left = -1;
  bool flash_key1_seen = false;

  void clear_counts() { accesses.clear(); }
  // The most-accessed register since clear_counts().
  std::pair<std::uintptr_t, std::uint32_t> hottest() const;
  // The console output up to now (the last DR write included).
  const std::string& output();
};

FakeChip& chip();
void reset_chip();

}  // namespace hip::test
