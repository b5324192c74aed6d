// firmware/app/param_store.hpp: the parameter record kept across power cycles in two slots of a
// ParamStorage (param_storage.hpp), written so that no erase happens while the control cycle runs
// and a power loss at any moment leaves the previous record in force.
//
// Each slot is a log of entries from byte 0: a 16-byte header, u32 sequence, u32 record length,
// u32 commit word (crc32 of the first eight bytes), u32 reserved (left erased); then the record
// (param_record.hpp) padded to whole words. The next entry follows the padded record. A length of
// 0 is the erase marker: "no record, the compiled-in defaults" (hipctl params erase), so erasing
// is a commit too. The newest entry is the committed one with the highest sequence over both slots
// (serial-number arithmetic; the sequence never takes 0xFFFFFFFF, the erased word).
//
// An entry is written in this order (param_commit.hpp, a few words per main-loop pass): sequence
// and length, the record, the commit word last; then it is read back. Power lost anywhere before
// the commit word leaves an entry that does not commit: ignored at boot, the previous entry stays
// the newest. Its length word (or a torn one) still tells the walk where the next entry would
// start; a length that runs past the slot, or a torn sequence word, ends the slot's log there
// (no more appends into that slot until it is erased). A slot's free space begins where its log
// ends; a commit goes there when the entry fits and the area reads erased, else at byte 0 of the
// other slot when that one is wholly erased, else it is refused (kNoErasedSpace).
//
// A slot takes at most kMaxEntriesPerSlot entries (then it counts as full), so finding the newest
// entry or the free space reads at most that many headers per slot: a bounded cost in the pass
// that answers a read or starts a commit.
//
// Erasing is for boot only (prepare(), before the cycle starts: a sector erase stalls every
// flash fetch for up to 2 s on the STM32F405): the slot that does not hold the newest entry is
// erased when it is not already blank, so the next commits of that session have a spare. A
// commit that moved to the spare leaves the old slot for the next boot to erase. Power lost during
// that erase: the slot is not blank at the next boot, which erases it again; the newest entry is in
// the other slot, untouched.
//
// Boot (load_newest): no committed entry, or the erase marker -> kEmpty (the node runs on its
// compiled-in defaults); the newest committed record decodes and passes every check -> kOk;
// otherwise -> kRefused with the decoder's finding: an older record is NOT used in its place,
// because a committed record that fails its CRC or its checks is damage or an incompatible
// upload, which a person must look at.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "firmware/app/param_storage.hpp"
#include "firmware/model/param_record.hpp"

namespace hip::app {

inline constexpr std::size_t kSlotHeaderBytes = 16;
inline constexpr std::size_t kMaxEntriesPerSlot = 64;

enum class LoadKind : std::uint8_t { kEmpty, kOk, kRefused };

struct LoadResult {
  LoadKind kind = LoadKind::kEmpty;
  model::RecordResult record{};  // kRefused: why
  std::uint32_t sequence = 0;    // of the newest committed entry
  std::size_t slot = 0;          // the slot holding it
  std::size_t length = 0;        // its record bytes (0: the erase marker, kEmpty)
  bool storage_error = false;    // a read failed (kRefused)
};

enum class StoreStatus : std::uint8_t {
  kOk = 0,
  kEraseFailed = 1,
  kProgramFailed = 2,
  kVerifyFailed = 3,
  kTooLarge = 4,
  kNoErasedSpace = 5,  // neither slot has erased room: restart the node (boot erases the spare)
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
    case StoreStatus::kNoErasedSpace:
      return "no erased flash left: restart the controller, its boot erases the spare slot";
  }
  return "unknown store status";
}

// The header's commit word for an entry of `sequence` and `length`.
std::uint32_t entry_commit_word(std::uint32_t sequence, std::uint32_t length) noexcept;

inline constexpr std::size_t padded_entry_bytes(std::size_t record_bytes) noexcept {
  return kSlotHeaderBytes + (record_bytes + 3) / 4 * 4;
}

// Where the next entry goes (ParamStore::place).
struct EntryPlace {
  StoreStatus status = StoreStatus::kOk;
  std::size_t slot = 0;
  std::size_t offset = 0;
  std::uint32_t sequence = 1;
};

class ParamStore {
 public:
  explicit ParamStore(ParamStorage& storage) noexcept : storage_(&storage) {}

  // Boot, before the cycle: erases the slot that does not hold the newest entry unless it is
  // blank (both, when neither holds a committed entry and they are not blank).
  StoreStatus prepare() noexcept;
  // The newest committed record, decoded into `out` only when it passes every check. `raw`
  // receives the record's bytes (for read-back), at most raw.size() of them.
  LoadResult load_newest(model::Parameters<double>& out, std::span<std::uint8_t> raw) noexcept;
  // The newest committed record's bytes into `raw` (length in the result), decoded or not.
  LoadResult read_newest(std::span<std::uint8_t> raw) noexcept;
  // Where an entry of `record_bytes` would be written now (never an area that is not erased).
  EntryPlace place(std::size_t record_bytes) noexcept;
  // The whole commit at once (param_commit.hpp run to its end): `record`, or with an empty
  // record the erase marker.
  StoreStatus store(std::span<const std::uint8_t> record) noexcept;
  // The erase marker: the next boot runs on the compiled-in defaults.
  StoreStatus erase_all() noexcept { return store({}); }

 private:
  struct Entry {
    bool found = false;
    std::uint32_t sequence = 0;
    std::size_t offset = 0;
    std::uint32_t length = 0;
  };
  struct SlotLog {
    Entry newest{};
    std::size_t end = 0;  // the log's end: free space from here
  };
  SlotLog walk(std::size_t slot) noexcept;
  bool blank(std::size_t slot, std::size_t offset, std::size_t bytes) noexcept;
  int newest(const SlotLog (&logs)[ParamStorage::kSlots]) const noexcept;  // -1: none committed

  ParamStorage* storage_;
};

}  // namespace hip::app
