// firmware/app/param_store.hpp: the parameter record kept across power cycles in two slots of a
// ParamStorage (param_storage.hpp), so that a power loss during a write leaves the previous record
// in force.
//
// Slot layout: bytes 0-15 the slot header, u32 sequence, u32 record length, u32 commit word
// (crc32 of the first eight bytes), u32 reserved; from byte 16 the record (param_record.hpp).
// A write goes to the slot that does not hold the newest record: erase it, program the record,
// then the header last, which commits it; then read everything back and compare. A write cut off
// anywhere before the commit word leaves a slot whose header is erased or does not check: the
// slot is ignored and the other one, untouched, is still the newest. The newest slot is the
// committed one with the higher sequence (serial-number arithmetic, so the 32-bit count may wrap).
//
// Boot (load_newest): no committed slot -> kEmpty (the node runs on its compiled-in defaults);
// the newest committed record decodes and passes every check -> kOk; otherwise -> kRefused with
// the decoder's finding: an older record is NOT used in its place, because a committed record that
// fails its CRC or its checks is damage or an incompatible upload, which a person must look at.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "firmware/app/param_storage.hpp"
#include "firmware/model/param_record.hpp"

namespace hip::app {

inline constexpr std::size_t kSlotHeaderBytes = 16;
inline constexpr std::size_t kSlotWrittenHeaderBytes = 12;  // sequence, length, commit word

enum class LoadKind : std::uint8_t { kEmpty, kOk, kRefused };

struct LoadResult {
  LoadKind kind = LoadKind::kEmpty;
  model::RecordResult record{};  // kRefused: why
  std::uint32_t sequence = 0;    // of the newest committed slot
  std::size_t slot = 0;
  std::size_t length = 0;      // record bytes in the slot
  bool storage_error = false;  // a read failed (kRefused)
};

enum class StoreStatus : std::uint8_t {
  kOk = 0,
  kEraseFailed = 1,
  kProgramFailed = 2,
  kVerifyFailed = 3,
  kTooLarge = 4
};

constexpr std::string_view store_status_name(StoreStatus s) noexcept {
  switch (s) {
    case StoreStatus::kOk:
      return "stored";
    case StoreStatus::kEraseFailed:
      return "erase failed";
    case StoreStatus::kProgramFailed:
      return "program failed";
    case StoreStatus::kVerifyFailed:
      return "read-back differs from what was written";
    case StoreStatus::kTooLarge:
      return "record larger than a slot";
  }
  return "unknown store status";
}

class ParamStore {
 public:
  explicit ParamStore(ParamStorage& storage) noexcept : storage_(&storage) {}

  // The newest committed record, decoded into `out` only when it passes every check. `raw`
  // receives the record's bytes (for read-back), at most raw.size() of them.
  LoadResult load_newest(model::Parameters<double>& out, std::span<std::uint8_t> raw) noexcept;
  // The newest committed record's bytes into `raw` (length in the result), decoded or not.
  LoadResult read_newest(std::span<std::uint8_t> raw) noexcept;
  // Writes `record` into the other slot and commits it (see the header).
  StoreStatus store(std::span<const std::uint8_t> record) noexcept;
  // Both slots erased: the next boot finds no record.
  StoreStatus erase_all() noexcept;

 private:
  struct SlotHeader {
    bool committed = false;
    std::uint32_t sequence = 0;
    std::uint32_t length = 0;
  };
  SlotHeader header(std::size_t slot) noexcept;
  int newest() noexcept;  // -1: none committed

  ParamStorage* storage_;
};

}  // namespace hip::app
