// firmware/app/param_store.cpp: see param_store.hpp for the slot layout and the write order.
#include "firmware/app/param_store.hpp"

#include <array>

namespace hip::app {
namespace {

// The record's little-endian field helpers (param_record.hpp).
void put_u32(std::uint8_t* p, std::uint32_t v) noexcept { model::detail::put_le(p, v, 4); }
std::uint32_t get_u32(const std::uint8_t* p) noexcept {
  return static_cast<std::uint32_t>(model::detail::get_le(p, 4));
}

// True when sequence a comes after b (serial-number arithmetic, RFC 1982 style).
bool later(std::uint32_t a, std::uint32_t b) noexcept {
  return static_cast<std::int32_t>(a - b) > 0;
}

}  // namespace

ParamStore::SlotHeader ParamStore::header(std::size_t slot) noexcept {
  std::array<std::uint8_t, kSlotHeaderBytes> h{};
  SlotHeader s;
  if (!storage_->read(slot, 0, h)) return s;
  s.sequence = get_u32(h.data());
  s.length = get_u32(h.data() + 4);
  const std::uint32_t commit = get_u32(h.data() + 8);
  s.committed = commit == model::crc32(std::span<const std::uint8_t>(h.data(), 8)) &&
                s.length <= storage_->slot_size() - kSlotHeaderBytes;
  return s;
}

int ParamStore::newest() noexcept {
  const SlotHeader a = header(0), b = header(1);
  if (a.committed && b.committed) return later(b.sequence, a.sequence) ? 1 : 0;
  if (a.committed) return 0;
  if (b.committed) return 1;
  return -1;
}

LoadResult ParamStore::read_newest(std::span<std::uint8_t> raw) noexcept {
  LoadResult r;
  const int n = newest();
  if (n < 0) return r;
  const SlotHeader h = header(static_cast<std::size_t>(n));
  r.slot = static_cast<std::size_t>(n);
  r.sequence = h.sequence;
  r.length = h.length < raw.size() ? h.length : raw.size();
  r.kind = LoadKind::kOk;
  if (!storage_->read(r.slot, kSlotHeaderBytes, raw.first(r.length))) {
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

StoreStatus ParamStore::store(std::span<const std::uint8_t> record) noexcept {
  if (record.size() > storage_->slot_size() - kSlotHeaderBytes) return StoreStatus::kTooLarge;
  const int n = newest();
  const std::size_t target = n == 0 ? 1 : 0;
  const std::uint32_t sequence = n < 0 ? 1 : header(static_cast<std::size_t>(n)).sequence + 1;
  if (!storage_->erase(target)) return StoreStatus::kEraseFailed;
  if (!storage_->program(target, kSlotHeaderBytes, record)) return StoreStatus::kProgramFailed;
  // The header's three words; its reserved word stays erased, so the commit word is the last
  // thing written.
  std::array<std::uint8_t, kSlotWrittenHeaderBytes> h{};
  put_u32(h.data(), sequence);
  put_u32(h.data() + 4, static_cast<std::uint32_t>(record.size()));
  put_u32(h.data() + 8, model::crc32(std::span<const std::uint8_t>(h.data(), 8)));
  if (!storage_->program(target, 0, h)) return StoreStatus::kProgramFailed;
  // Read back in pieces (no buffer of a slot's size on the MCU's stack).
  std::array<std::uint8_t, 64> chunk{};
  for (std::size_t off = 0; off < record.size(); off += chunk.size()) {
    const std::size_t len = record.size() - off < chunk.size() ? record.size() - off : chunk.size();
    if (!storage_->read(target, kSlotHeaderBytes + off, std::span<std::uint8_t>(chunk).first(len)))
      return StoreStatus::kVerifyFailed;
    for (std::size_t i = 0; i < len; ++i) {
      if (chunk[i] != record[off + i]) return StoreStatus::kVerifyFailed;
    }
  }
  const SlotHeader back = header(target);
  if (!back.committed || back.sequence != sequence || back.length != record.size())
    return StoreStatus::kVerifyFailed;
  return StoreStatus::kOk;
}

StoreStatus ParamStore::erase_all() noexcept {
  for (std::size_t s = 0; s < ParamStorage::kSlots; ++s) {
    if (!storage_->erase(s)) return StoreStatus::kEraseFailed;
  }
  return StoreStatus::kOk;
}

}  // namespace hip::app
