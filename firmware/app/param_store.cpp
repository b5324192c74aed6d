// firmware/app/param_store.cpp: see param_store.hpp for the slot log, the write order and the
// boot-time erase.
#include "firmware/app/param_store.hpp"

#include <array>

#include "firmware/app/param_commit.hpp"

namespace hip::app {
namespace {

std::uint32_t get_u32(const std::uint8_t* p) noexcept {
  return static_cast<std::uint32_t>(model::detail::get_le(p, 4));
}

// True when sequence a comes after b (serial-number arithmetic, RFC 1982 style).
bool later(std::uint32_t a, std::uint32_t b) noexcept {
  return static_cast<std::int32_t>(a - b) > 0;
}

constexpr std::uint32_t kErasedWord = 0xFFFFFFFFu;

}  // namespace

std::uint32_t entry_commit_word(std::uint32_t sequence, std::uint32_t length) noexcept {
  std::array<std::uint8_t, 8> h{};
  model::detail::put_le(h.data(), sequence, 4);
  model::detail::put_le(h.data() + 4, length, 4);
  return model::crc32(std::span<const std::uint8_t>(h));
}

ParamStore::SlotLog ParamStore::walk(std::size_t slot) noexcept {
  SlotLog log;
  const std::size_t size = storage_->slot_size();
  std::size_t off = 0;
  for (std::size_t k = 0; k < kMaxEntriesPerSlot && off + kSlotHeaderBytes <= size; ++k) {
    std::array<std::uint8_t, kSlotHeaderBytes> h{};
    if (!storage_->read(slot, off, h)) break;
    const std::uint32_t seq = get_u32(h.data()), len = get_u32(h.data() + 4);
    if (seq == kErasedWord) {  // the free space begins here
      log.end = off;
      return log;
    }
    // A length past the slot (a torn length word): nothing after it can be trusted.
    if (len > size - off - kSlotHeaderBytes) break;
    if (get_u32(h.data() + 8) == entry_commit_word(seq, len) &&
        (!log.newest.found || later(seq, log.newest.sequence)))
      log.newest = Entry{true, seq, off, len};
    off += padded_entry_bytes(len);
  }
  log.end = size;  // full, or its log broken: no appends until it is erased
  return log;
}

int ParamStore::newest(const SlotLog (&logs)[ParamStorage::kSlots]) const noexcept {
  const Entry &a = logs[0].newest, &b = logs[1].newest;
  if (a.found && b.found) return later(b.sequence, a.sequence) ? 1 : 0;
  if (a.found) return 0;
  if (b.found) return 1;
  return -1;
}

bool ParamStore::blank(std::size_t slot, std::size_t offset, std::size_t bytes) noexcept {
  std::array<std::uint8_t, 64> chunk{};
  for (std::size_t off = 0; off < bytes; off += chunk.size()) {
    const std::size_t len = bytes - off < chunk.size() ? bytes - off : chunk.size();
    const std::span<std::uint8_t> part = std::span<std::uint8_t>(chunk).first(len);
    if (!storage_->read(slot, offset + off, part)) return false;
    for (const std::uint8_t b : part) {
      if (b != 0xFF) return false;
    }
  }
  return true;
}

StoreStatus ParamStore::prepare() noexcept {
  const SlotLog logs[ParamStorage::kSlots] = {walk(0), walk(1)};
  const int n = newest(logs);
  const std::size_t size = storage_->slot_size();
  for (std::size_t s = 0; s < ParamStorage::kSlots; ++s) {
    if (n == static_cast<int>(s) || blank(s, 0, size)) continue;
    if (!storage_->erase(s)) return StoreStatus::kEraseFailed;
  }
  return StoreStatus::kOk;
}

LoadResult ParamStore::read_newest(std::span<std::uint8_t> raw) noexcept {
  LoadResult r;
  const SlotLog logs[ParamStorage::kSlots] = {walk(0), walk(1)};
  const int n = newest(logs);
  if (n < 0) return r;
  const Entry& e = logs[n].newest;
  r.slot = static_cast<std::size_t>(n);
  r.sequence = e.sequence;
  if (e.length == 0) return r;  // the erase marker: no record
  r.length = e.length < raw.size() ? e.length : raw.size();
  r.kind = LoadKind::kOk;
  if (!storage_->read(r.slot, e.offset + kSlotHeaderBytes, raw.first(r.length))) {
    r.kind = LoadKind::kRefused;
    r.storage_error = true;
  }
  return r;
}

LoadResult ParamStore::load_newest(model::Parameters<double>& out,
                                   std::span<std::uint8_t> raw) noexcept {
  LoadResult r = read_newest(raw);
  if (r.kind != LoadKind::kOk) return r;
  r.record = model::decode_record(raw.first(r.length), out);
  if (!r.record.ok()) r.kind = LoadKind::kRefused;
  return r;
}

EntryPlace ParamStore::place(std::size_t record_bytes) noexcept {
  EntryPlace p;
  const std::size_t size = storage_->slot_size();
  const std::size_t bytes = padded_entry_bytes(record_bytes);
  if (record_bytes > size - kSlotHeaderBytes) {
    p.status = StoreStatus::kTooLarge;
    return p;
  }
  const SlotLog logs[ParamStorage::kSlots] = {walk(0), walk(1)};
  const int n = newest(logs);
  if (n >= 0) {
    p.sequence = logs[n].newest.sequence + 1;
    if (p.sequence == kErasedWord) p.sequence = 0;
  }
  // The slot of the newest entry first (or slot 0), then the other one from its start.
  const std::size_t first = n < 0 ? 0 : static_cast<std::size_t>(n);
  const std::size_t other = 1 - first;
  if (logs[first].end <= size - bytes && blank(first, logs[first].end, bytes)) {
    p.slot = first;
    p.offset = logs[first].end;
  } else if (logs[other].end == 0 && blank(other, 0, bytes)) {
    p.slot = other;
    p.offset = 0;
  } else {
    p.status = StoreStatus::kNoErasedSpace;
  }
  return p;
}

StoreStatus ParamStore::store(std::span<const std::uint8_t> record) noexcept {
  ParamCommit c;
  c.start(*storage_, place(record.size()), record);
  while (c.busy()) c.step(ParamCommit::kWordsPerPass);
  return c.status();
}

}  // namespace hip::app
