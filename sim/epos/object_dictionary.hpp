// sim/epos/object_dictionary.hpp: the emulated EPOS4's object dictionary (CiA 301 7.4): one
// table of entries (index, sub-index, name, data type, access, PDO-mappable flag, value range,
// EPOS4 default) and the values of one node. The same table feeds the SDO server, the PDO engine
// and the EDS export (CiA 306), so what the drive answers and what its EDS says cannot disagree.
// Generic checks (existence, access right, length, range) live here; device-state and PDO-mapping
// rules live in the drive (Epos4Drive::validate_write), because they depend on its state.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "firmware/canopen/cia301.hpp"
#include "firmware/canopen/epos4_objects.hpp"

namespace hip::sim::epos {

// CiA 301 data type indices (as written to the EDS DataType key).
enum class DataType : std::uint16_t {
  kI8 = 0x0002,
  kI16 = 0x0003,
  kI32 = 0x0004,
  kU8 = 0x0005,
  kU16 = 0x0006,
  kU32 = 0x0007,
  kVisibleString = 0x0009,
};

enum class Access : std::uint8_t { kRo, kWo, kRw, kConst };

// CiA 306 object codes: a plain variable, an array (all subs of one type) or a record.
enum class ObjectKind : std::uint8_t { kVar = 7, kArray = 8, kRecord = 9 };

struct Entry {
  std::uint16_t index = 0;
  std::uint8_t sub = 0;
  std::string_view object_name;  // the object's name (same for all its sub-indices)
  std::string_view name;         // this sub-index's name (= object_name for a kVar)
  ObjectKind kind = ObjectKind::kVar;
  DataType type = DataType::kU8;
  Access access = Access::kRo;
  bool pdo_mappable = false;
  std::int64_t min = 0;
  std::int64_t max = 0;
  std::int64_t default_value = 0;
  bool node_relative = false;               // default is default_value + node id ("$NODEID+...")
  std::span<const std::int64_t> allowed{};  // non-empty: the only valid values (else 0x06090030)
  std::string_view text{};                  // kVisibleString: the (constant) content

  constexpr canopen::ObjectAddress address() const { return {index, sub}; }
};

// Size in bytes of a value of this type (strings: the entry's text length).
std::size_t value_size(const Entry& e) noexcept;
constexpr std::uint8_t value_bits(DataType t) noexcept {
  switch (t) {
    case DataType::kI8:
    case DataType::kU8:
      return 8;
    case DataType::kI16:
    case DataType::kU16:
      return 16;
    case DataType::kI32:
    case DataType::kU32:
      return 32;
    case DataType::kVisibleString:
      return 0;
  }
  return 0;
}
bool is_signed(DataType t) noexcept;

// Little-endian encode of an integer value into out (value_size(e) bytes; out must be that big).
void encode_value(const Entry& e, std::int64_t value, std::span<std::uint8_t> out) noexcept;
// Little-endian decode of exactly value_size(e) bytes, sign-extended for signed types.
std::int64_t decode_value(const Entry& e, std::span<const std::uint8_t> in) noexcept;

// The EPOS4 entries this emulator implements, sorted by (index, sub).
std::span<const Entry> epos4_entries() noexcept;

class ObjectDictionary {
 public:
  explicit ObjectDictionary(canopen::NodeId node);
  // Another table (sorted by index, sub; must outlive the dictionary): protocol tests.
  ObjectDictionary(canopen::NodeId node, std::span<const Entry> table);

  canopen::NodeId node() const noexcept { return node_; }

  // Power-on / NMT reset node: every value to its default. Reset communication: 1000..1FFF only.
  void reset_all() noexcept;
  void reset_communication() noexcept;

  // Lookup. row() is the position in entries(); -1 when absent. An open-addressing hash of
  // (index, sub), built once at construction: the drive reads its objects many times per
  // 0.1 ms step in lockstep, and a binary search over the table was the emulator's main cost.
  // The slot count is fixed, so for the constant addresses of epos4_objects.hpp the hash folds
  // at compile time and a lookup is a load and a compare.
  int row(std::uint16_t index, std::uint8_t sub) const noexcept {
    const std::uint32_t key = (std::uint32_t{index} << 8) | sub;
    for (std::size_t h = hash(key);; h = (h + 1) & (kSlots - 1)) {
      const std::uint32_t k = slot_key_[h];
      if (k == key + 1) return slot_row_[h];
      if (k == 0) return -1;
    }
  }
  int row(canopen::ObjectAddress a) const noexcept { return row(a.index, a.sub); }
  bool has_index(std::uint16_t index) const noexcept;
  std::span<const Entry> entries() const noexcept { return entries_; }
  const Entry& entry(int row) const noexcept { return entries_[static_cast<std::size_t>(row)]; }

  // Values. The address must exist (checked by the callers that take it from the bus).
  std::int64_t get(canopen::ObjectAddress a) const noexcept {
    const int r = row(a);
    return r < 0 ? 0 : values_[static_cast<std::size_t>(r)];
  }
  void set(canopen::ObjectAddress a, std::int64_t v) noexcept {
    const int r = row(a);
    if (r >= 0) values_[static_cast<std::size_t>(r)] = v;
  }
  std::int64_t get_row(int row) const noexcept { return values_[static_cast<std::size_t>(row)]; }
  void set_row(int row, std::int64_t v) noexcept { values_[static_cast<std::size_t>(row)] = v; }
  std::int64_t default_of(const Entry& e) const noexcept;

  // Generic SDO checks. check_read: existence and access. check_write: existence, access,
  // length (bytes given vs. the type), range and value set; on success `value` is decoded.
  canopen::SdoAbort check_read(std::uint16_t index, std::uint8_t sub) const noexcept;
  canopen::SdoAbort check_write(std::uint16_t index, std::uint8_t sub,
                                std::span<const std::uint8_t> data,
                                std::int64_t& value) const noexcept;
  // Range/value-set check of an already decoded value.
  static canopen::SdoAbort check_range(const Entry& e, std::int64_t value) noexcept;

 private:
  canopen::NodeId node_;
  static constexpr unsigned kSlotBits = 10;
  static constexpr std::size_t kSlots = std::size_t{1}
                                        << kSlotBits;  // > 4x the EPOS4 table (172 rows)
  static constexpr std::size_t hash(std::uint32_t key) noexcept {
    return static_cast<std::size_t>((key * 0x9E3779B1u) >> (32 - kSlotBits));
  }
  void build_index();

  std::span<const Entry> entries_;
  std::vector<std::int64_t> values_;
  std::array<std::uint32_t, kSlots> slot_key_{};  // key + 1; 0 = empty
  std::array<std::int16_t, kSlots> slot_row_{};
};

}  // namespace hip::sim::epos
