// tests/app/test_param_store.cpp: the two-slot parameter store (firmware/app/param_store.hpp) on
// a memory medium with flash semantics: a record stored is the one the next boot loads; a write
// cut off at any byte leaves the previous record in force; a committed record that is corrupt or
// incompatible is refused at boot (motion locked, one log line), never replaced by an older one.
#include <gtest/gtest.h>

#include <string>

#include "firmware/app/memory_param_storage.hpp"
#include "firmware/app/param_service.hpp"
#include "firmware/app/param_store.hpp"
#include "firmware/model/default_parameters.hpp"
#include "firmware/model/params_toml.hpp"

namespace hip::app {
namespace {

using model::Parameters;

Parameters<double> heavier(double payload_kg) {
  Parameters<double> p = model::leg_payload_parameters<double>();
  p.payload.mass = payload_kg;
  return p;
}

std::string line_of(const BootParameters& b) {
  std::array<char, 200> buf{};
  return std::string(boot_line(b, buf));
}

TEST(ParamStore, EmptyStorageBootsOnTheDefaultsAndSaysSo) {
  MemoryParamStorage<> mem;
  const BootParameters b = boot_parameters(&mem, model::default_parameters<double>());
  EXPECT_EQ(b.load.kind, LoadKind::kEmpty);
  EXPECT_FALSE(b.motion_locked);
  EXPECT_TRUE(model::identical(b.params, model::default_parameters<double>()));
  EXPECT_EQ(line_of(b), "params: no record stored, compiled-in defaults");
  const BootParameters none = boot_parameters(nullptr, model::default_parameters<double>());
  EXPECT_EQ(line_of(none), "params: no parameter storage, compiled-in defaults");
}

TEST(ParamStore, TheNewestRecordIsLoadedAndSlotsAlternate) {
  MemoryParamStorage<> mem;
  ParamStore store(mem);
  for (int k = 1; k <= 4; ++k) {
    const Parameters<double> p = heavier(0.5 * k);
    const int erases = mem.erases();
    ASSERT_EQ(store.store(model::encode_record(p)), StoreStatus::kOk);
    EXPECT_EQ(mem.erases(), erases);  // a store only programs
    const BootParameters b = boot_parameters(&mem, model::default_parameters<double>());
    ASSERT_EQ(b.load.kind, LoadKind::kOk);
    EXPECT_EQ(b.load.sequence, static_cast<std::uint32_t>(k));
    EXPECT_EQ(b.load.slot, static_cast<std::size_t>((k - 1) % 2));
    EXPECT_TRUE(model::identical(b.params, p));
    EXPECT_FALSE(b.motion_locked);
    EXPECT_EQ(line_of(b), "params: record " + std::to_string(k) + " (slot " +
                              std::to_string((k - 1) % 2) + ") in use");
  }
  // A 2048-byte slot holds one record: each boot erased the slot the newest did not use.
  EXPECT_EQ(mem.erases(), 3);
  ASSERT_EQ(store.erase_all(), StoreStatus::kOk);
  EXPECT_EQ(boot_parameters(&mem, model::default_parameters<double>()).load.kind, LoadKind::kEmpty);
}

// Power lost after every possible number of programmed bytes of the second write (sequence and
// length, the record, the commit word last): until the commit word is complete the first record
// stays in force.
TEST(ParamStore, AWriteCutOffAnywhereLeavesTheOldRecord) {
  const Parameters<double> first = heavier(1.0), second = heavier(2.0);
  const model::RecordBytes second_bytes = model::encode_record(second);
  const std::size_t total = second_bytes.size() + 12;  // and the header's three words
  int old_kept = 0, new_in_force = 0;
  for (std::size_t cut = 0; cut <= total; ++cut) {
    MemoryParamStorage<> mem;
    ParamStore store(mem);
    ASSERT_EQ(store.store(model::encode_record(first)), StoreStatus::kOk);
    mem.cut_after_bytes(cut);
    const StoreStatus s = store.store(second_bytes);
    mem.restore_power();
    const BootParameters b = boot_parameters(&mem, model::default_parameters<double>());
    ASSERT_EQ(b.load.kind, LoadKind::kOk) << "cut after " << cut << " bytes";
    EXPECT_FALSE(b.motion_locked);
    if (cut < total) {
      EXPECT_EQ(s, StoreStatus::kProgramFailed) << cut;
      EXPECT_TRUE(model::identical(b.params, first)) << "cut after " << cut << " bytes";
      ++old_kept;
    } else {
      EXPECT_EQ(s, StoreStatus::kOk);
      EXPECT_TRUE(model::identical(b.params, second));
      ++new_in_force;
    }
  }
  EXPECT_EQ(old_kept, static_cast<int>(total));
  EXPECT_EQ(new_in_force, 1);
}

// The order a medium with a write cache (hip-firmware's file, param_storage.hpp) needs: the
// record is flushed before the commit word is programmed, and the commit word is flushed before
// the commit reports success; nothing else is flushed, so a commit costs two fsyncs.
TEST(ParamStore, ACommitFlushesJustBeforeAndAfterItsCommitWord) {
  struct Recording final : ParamStorage {
    MemoryParamStorage<> mem;
    std::string events;  // 'p' a program, 'c' the commit word's program, 'f' a flush
    std::size_t commit_offset = 0;
    std::size_t slot_size() const noexcept override { return mem.slot_size(); }
    bool read(std::size_t slot, std::size_t offset, std::span<std::uint8_t> out) noexcept override {
      return mem.read(slot, offset, out);
    }
    bool erase(std::size_t slot) noexcept override { return mem.erase(slot); }
    bool program(std::size_t slot, std::size_t offset,
                 std::span<const std::uint8_t> data) noexcept override {
      events += offset == commit_offset ? 'c' : 'p';
      return mem.program(slot, offset, data);
    }
    bool flush() noexcept override {
      events += 'f';
      return true;
    }
  } medium;
  ParamStore store(medium);
  const model::RecordBytes bytes = model::encode_record(heavier(1.5));
  medium.commit_offset = store.place(bytes.size()).offset + 8;
  ASSERT_EQ(store.store(bytes), StoreStatus::kOk);
  const std::size_t words = 2 + (bytes.size() + 3) / 4;  // sequence, length, the record
  EXPECT_EQ(medium.events, std::string(words, 'p') + "fcf");
  EXPECT_TRUE(model::identical(boot_parameters(&medium, model::default_parameters<double>()).params,
                               heavier(1.5)));
}

// Commits in one session append to the slot's log without an erase; a full slot moves on to the
// erased spare; with neither left a commit is refused, and the next boot erases the slot the
// newest entry is not in. The erase marker (erase_all) brings back the compiled-in defaults.
TEST(ParamStore, CommitsAppendWithoutEraseUntilTheBootErasesTheSpare) {
  MemoryParamStorage<8192> mem;  // six entries a slot
  ParamStore store(mem);
  const std::size_t entry = padded_entry_bytes(model::kRecordBytes);
  ASSERT_EQ(entry, kSlotHeaderBytes + model::kRecordBytes);  // whole words: no padding
  ASSERT_EQ(8192 / entry, 6u);
  int k = 0;
  for (; k < 12; ++k) {
    const EntryPlace at = store.place(model::kRecordBytes);
    ASSERT_EQ(at.status, StoreStatus::kOk) << k;
    EXPECT_EQ(at.slot, static_cast<std::size_t>(k / 6)) << k;
    EXPECT_EQ(at.offset, (k % 6) * entry) << k;
    EXPECT_EQ(at.sequence, static_cast<std::uint32_t>(k + 1));
    ASSERT_EQ(store.store(model::encode_record(heavier(0.1 * (k + 1)))), StoreStatus::kOk);
  }
  EXPECT_EQ(mem.erases(), 0);
  EXPECT_EQ(store.store(model::encode_record(heavier(9.0))), StoreStatus::kNoErasedSpace);
  BootParameters b = boot_parameters(&mem, model::default_parameters<double>());
  EXPECT_EQ(mem.erases(), 1);  // slot 0: the newest is in slot 1
  ASSERT_EQ(b.load.kind, LoadKind::kOk);
  EXPECT_EQ(b.load.sequence, 12u);
  EXPECT_TRUE(model::identical(b.params, heavier(0.1 * 12)));
  ASSERT_EQ(store.store(model::encode_record(heavier(3.0))), StoreStatus::kOk);  // slot 0 again
  ASSERT_EQ(store.erase_all(), StoreStatus::kOk);
  b = boot_parameters(&mem, model::default_parameters<double>());
  EXPECT_EQ(b.load.kind, LoadKind::kEmpty);
  EXPECT_EQ(b.load.sequence, 14u);
  EXPECT_EQ(line_of(b), "params: no record stored, compiled-in defaults");
  // A torn write in the same session: its area is not erased any more, so the next commit goes on
  // after it.
  mem.cut_after_bytes(100);
  EXPECT_EQ(store.store(model::encode_record(heavier(4.0))), StoreStatus::kProgramFailed);
  mem.restore_power();
  ASSERT_EQ(store.store(model::encode_record(heavier(5.0))), StoreStatus::kOk);
  b = boot_parameters(&mem, model::default_parameters<double>());
  ASSERT_EQ(b.load.kind, LoadKind::kOk);
  EXPECT_TRUE(model::identical(b.params, heavier(5.0)));
}

TEST(ParamStore, ACorruptNewestRecordIsRefusedNotReplacedByTheOlderOne) {
  MemoryParamStorage<> mem;
  ParamStore store(mem);
  ASSERT_EQ(store.store(model::encode_record(heavier(1.0))), StoreStatus::kOk);
  ASSERT_EQ(store.store(model::encode_record(heavier(2.0))), StoreStatus::kOk);  // slot 1, newest
  mem.slot(1)[kSlotHeaderBytes + 300] ^= 0x04;                                   // one bit flips
  const BootParameters b = boot_parameters(&mem, model::default_parameters<double>());
  EXPECT_EQ(b.load.kind, LoadKind::kRefused);
  EXPECT_EQ(b.load.record.status, model::RecordStatus::kCrc);
  EXPECT_TRUE(b.motion_locked);
  EXPECT_TRUE(model::identical(b.params, model::default_parameters<double>()));
  EXPECT_EQ(line_of(b),
            "params: record 2 (slot 1) refused: CRC mismatch (corrupt record); motion locked, "
            "compiled-in "
            "defaults until a valid record is stored and the node restarts");
}

TEST(ParamStore, AnIncompatibleOrOutOfRangeRecordIsRefusedWithItsReason) {
  {
    MemoryParamStorage<> mem;
    model::RecordBytes r = model::encode_record(heavier(1.0));
    r[4] = 3;  // format version 3, which this firmware does not know
    ASSERT_EQ(ParamStore(mem).store(r), StoreStatus::kOk);
    const BootParameters b = boot_parameters(&mem, model::default_parameters<double>());
    EXPECT_TRUE(b.motion_locked);
    EXPECT_EQ(b.load.record.status, model::RecordStatus::kVersion);
    EXPECT_NE(line_of(b).find("refused: incompatible format version 3;"), std::string::npos)
        << line_of(b);
  }
  {
    MemoryParamStorage<> mem;
    Parameters<double> p = heavier(1.0);
    p.drive[2].gear_ratio = -12;
    ASSERT_EQ(ParamStore(mem).store(model::encode_record(p)), StoreStatus::kOk);
    const BootParameters b = boot_parameters(&mem, model::default_parameters<double>());
    EXPECT_TRUE(b.motion_locked);
    EXPECT_EQ(b.load.record.status, model::RecordStatus::kValue);
    EXPECT_NE(line_of(b).find("(drive_3.gear_ratio: must be positive)"), std::string::npos)
        << line_of(b);
  }
}

}  // namespace
}  // namespace hip::app
