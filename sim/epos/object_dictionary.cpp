// sim/epos/object_dictionary.cpp: value storage, encoding and the generic SDO checks of the
// emulated object dictionary (CiA 301 7.4, abort codes 7.2.4.3.17). The table is in od_table.cpp.
#include "sim/epos/object_dictionary.hpp"

#include <algorithm>
#include <stdexcept>

namespace hip::sim::epos {

using canopen::SdoAbort;

std::size_t value_size(const Entry& e) noexcept {
  if (e.type == DataType::kVisibleString) return e.text.size();
  return value_bits(e.type) / 8u;
}

bool is_signed(DataType t) noexcept {
  return t == DataType::kI8 || t == DataType::kI16 || t == DataType::kI32;
}

void encode_value(const Entry& e, std::int64_t value, std::span<std::uint8_t> out) noexcept {
  if (e.type == DataType::kVisibleString) {
    const std::size_t n = std::min(out.size(), e.text.size());
    for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<std::uint8_t>(e.text[i]);
    return;
  }
  const auto u = static_cast<std::uint64_t>(value);
  const std::size_t n = std::min(out.size(), value_size(e));
  for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<std::uint8_t>(u >> (8 * i));
}

std::int64_t decode_value(const Entry& e, std::span<const std::uint8_t> in) noexcept {
  const std::size_t n = std::min(in.size(), value_size(e));
  std::uint64_t u = 0;
  for (std::size_t i = 0; i < n; ++i) u |= std::uint64_t{in[i]} << (8 * i);
  if (is_signed(e.type) && n > 0 && n < 8 && (u >> (8 * n - 1)) & 1u) {
    u |= ~std::uint64_t{0} << (8 * n);
  }
  return static_cast<std::int64_t>(u);
}

ObjectDictionary::ObjectDictionary(canopen::NodeId node)
    : ObjectDictionary(node, epos4_entries()) {}

ObjectDictionary::ObjectDictionary(canopen::NodeId node, std::span<const Entry> table)
    : node_(node), entries_(table), values_(entries_.size(), 0) {
  build_index();
  reset_all();
}

void ObjectDictionary::build_index() {
  // Linear probing needs a free slot to end a miss; keep the load factor at most 1/2.
  if (entries_.size() > kSlots / 2)
    throw std::length_error("object dictionary: table too large for its index");
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    const std::uint32_t key = (std::uint32_t{entries_[i].index} << 8) | entries_[i].sub;
    std::size_t h = hash(key);
    while (slot_key_[h] != 0 && slot_key_[h] != key + 1) h = (h + 1) & (kSlots - 1);
    if (slot_key_[h] != 0) continue;  // a duplicate address: the first row wins (as the search did)
    slot_key_[h] = key + 1;
    slot_row_[h] = static_cast<std::int16_t>(i);
  }
}

std::int64_t ObjectDictionary::default_of(const Entry& e) const noexcept {
  return e.node_relative ? e.default_value + node_ : e.default_value;
}

void ObjectDictionary::reset_all() noexcept {
  for (std::size_t i = 0; i < entries_.size(); ++i) values_[i] = default_of(entries_[i]);
}

void ObjectDictionary::reset_communication() noexcept {
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    if (entries_[i].index >= 0x1000 && entries_[i].index <= 0x1FFF) {
      values_[i] = default_of(entries_[i]);
    }
  }
}

bool ObjectDictionary::has_index(std::uint16_t index) const noexcept {
  const auto it = std::lower_bound(entries_.begin(), entries_.end(), index,
                                   [](const Entry& e, std::uint16_t i) { return e.index < i; });
  return it != entries_.end() && it->index == index;
}

SdoAbort ObjectDictionary::check_read(std::uint16_t index, std::uint8_t sub) const noexcept {
  const int r = row(index, sub);
  if (r < 0) return has_index(index) ? SdoAbort::kNoSubindex : SdoAbort::kNoObject;
  if (entry(r).access == Access::kWo) return SdoAbort::kWriteOnly;
  return SdoAbort::kNone;
}

SdoAbort ObjectDictionary::check_range(const Entry& e, std::int64_t value) noexcept {
  if (!e.allowed.empty()) {
    return std::find(e.allowed.begin(), e.allowed.end(), value) == e.allowed.end()
               ? SdoAbort::kRange
               : SdoAbort::kNone;
  }
  if (value > e.max) return SdoAbort::kTooHigh;
  if (value < e.min) return SdoAbort::kTooLow;
  return SdoAbort::kNone;
}

SdoAbort ObjectDictionary::check_write(std::uint16_t index, std::uint8_t sub,
                                       std::span<const std::uint8_t> data,
                                       std::int64_t& value) const noexcept {
  const int r = row(index, sub);
  if (r < 0) return has_index(index) ? SdoAbort::kNoSubindex : SdoAbort::kNoObject;
  const Entry& e = entry(r);
  if (e.access == Access::kRo || e.access == Access::kConst) return SdoAbort::kReadOnly;
  const std::size_t size = value_size(e);
  if (data.size() > size) return SdoAbort::kTooLong;
  if (data.size() < size) return SdoAbort::kTooShort;
  value = decode_value(e, data);
  return check_range(e, value);
}

}  // namespace hip::sim::epos
