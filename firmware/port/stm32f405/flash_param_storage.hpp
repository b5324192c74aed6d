// firmware/port/stm32f405/flash_param_storage.hpp: the MCU's parameter storage
// (app::ParamStorage) in the two last flash sectors of the STM32F405 (RM0090 section 3.3, table 5:
// sector 10 at 0x080C0000 and sector 11 at 0x080E0000, 128 KB each), one slot per sector so that
// erasing one slot never touches the other (param_store.hpp keeps the previous record there).
// Sectors 10 and 11 because the image grows up from sector 0 at 0x08000000 and is far smaller
// than the 768 KB below them (tests/mcu/check_param_sectors.py checks the sector map, the linker
// script and every built image against these constants); a sector of the image can never be erased.
//
// Erase and program follow RM0090 section 3.5: wait until SR.BSY is clear; unlock CR with KEY1
// then KEY2 in KEYR (3.5.1); clear stale error flags; PSIZE x32 (the boards run at 3.3 V, 3.5.2);
// sector erase: SER with SNB, then STRT, wait for BSY (3.5.3); program: PG, one 32-bit write per
// word, wait for BSY after each (3.5.4); check OPERR/WRPERR/PGAERR/PGPERR/PGSERR; set LOCK again.
// A sector erase takes up to 2 s (DS8626 table 43 at x32), and while it runs every fetch from
// flash stalls: the erase is started and waited for by a function in SRAM (section .ramfunc, in
// .data, copied there at start-up) with interrupts masked, which feeds the IWDG while it waits, so
// the watchdog does not reset the chip. The store erases only at boot, before the cycle starts
// (param_store.hpp: ParamStore::prepare); a commit programs a few words per pass
// (param_commit.hpp). Reads are plain loads from the memory-mapped sector. QEMU's netduinoplus2
// does not model the flash interface: the sequence is checked on the simulated register file
// (tests/mcu/mcu_flash_test.cpp), never on QEMU.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "firmware/app/param_storage.hpp"

namespace hip::port {

inline constexpr std::array<std::uint32_t, 2> kParamSectors{10, 11};
inline constexpr std::array<std::uintptr_t, 2> kParamSectorAddress{0x080C0000u, 0x080E0000u};
inline constexpr std::size_t kParamSectorBytes = 128u * 1024u;

class FlashParamStorage final : public app::ParamStorage {
 public:
  std::size_t slot_size() const noexcept override { return kParamSectorBytes; }
  bool read(std::size_t slot, std::size_t offset, std::span<std::uint8_t> out) noexcept override;
  bool erase(std::size_t slot) noexcept override;
  // Whole 32-bit words only (offset and size multiples of 4), as the store writes them.
  bool program(std::size_t slot, std::size_t offset,
               std::span<const std::uint8_t> data) noexcept override;
  std::uint32_t last_status() const noexcept { return last_sr_; }  // SR after the last operation

 private:
  bool unlock() noexcept;
  void lock() noexcept;
  std::uint32_t last_sr_ = 0;
};

}  // namespace hip::port
