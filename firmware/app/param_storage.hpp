// firmware/app/param_storage.hpp: where the node keeps its parameter record, as the two-slot store
// (param_store.hpp) sees it: two slots of slot_size() bytes with flash semantics. An erased slot
// reads 0xFF everywhere; program() only writes bytes of an erased area (on flash it can only clear
// bits); erase() sets a whole slot back to 0xFF. Implementations: a flash sector per slot on the
// MCU (port/stm32f405/flash_param_storage.hpp), a file on Linux (port/linux/file_param_storage.hpp,
// hip-firmware --param-store FILE), memory in tests and lockstep (memory_param_storage.hpp).
// Each call may block for as long as the medium takes: a sector erase on the STM32F405 takes up
// to seconds, so erase() is called only at boot, before the cycle (ParamStore::prepare); a program
// call during the cycle carries a few words (param_commit.hpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace hip::app {

class ParamStorage {
 public:
  static constexpr std::size_t kSlots = 2;

  virtual ~ParamStorage() = default;
  virtual std::size_t slot_size() const noexcept = 0;
  // false: the medium failed (or offset + size exceeds the slot).
  virtual bool read(std::size_t slot, std::size_t offset, std::span<std::uint8_t> out) noexcept = 0;
  virtual bool erase(std::size_t slot) noexcept = 0;
  virtual bool program(std::size_t slot, std::size_t offset,
                       std::span<const std::uint8_t> data) noexcept = 0;
  // Makes every program so far durable before any later one: a commit calls it before its
  // commit word (the record is on the medium before the word that makes it the newest) and
  // after it (the entry is on the medium before the node reports it stored). A no-op where a
  // program is durable when it returns (flash, memory).
  virtual bool flush() noexcept { return true; }
};

}  // namespace hip::app
