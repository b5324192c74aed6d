// sim/epos/parameter_store.hpp: the emulated EPOS4's non-volatile parameter memory (CiA 301
// 7.5.2.13 / 7.5.2.14: 1010h store parameters with the "save" signature, 1011h restore default
// parameters with "load"). A drive saves its parameters here; at power-on and NMT reset it takes
// its defaults and then what was saved (Epos4Drive::boot). "load" clears a node's record, so the
// next reset brings back the factory defaults, as on the EPOS4.
//
// With a file (epos-sim --store FILE) every save and clear rewrites the file atomically (a
// temporary file beside it, flushed, then renamed over it), so a crash leaves the old or the new
// record, never half of one. The file is text guarded by a CRC-32 over everything above its last
// line:
//   epos-sim parameter store 1
//   node 1 0x6060:00 10
//   ...
//   crc32 0x1A2B3C4D
// load() refuses a file that is not exactly this (wrong header, malformed line, CRC mismatch, an
// object the drive does not have or cannot write, a value out of its range) with one line naming
// the file, the line and the problem; a missing file is an empty store.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "firmware/canopen/cia301.hpp"
#include "firmware/canopen/epos4_objects.hpp"

namespace hip::sim::epos {

struct StoredValue {
  canopen::ObjectAddress object{};
  std::int64_t value = 0;
};

class ParameterStore {
 public:
  explicit ParameterStore(std::string path = {}) : path_(std::move(path)) {}

  // Reads the file (if any). Empty string on success, else the one-line problem.
  std::string load();
  // Replaces a node's record; false (and error()) when the file cannot be written.
  bool save(canopen::NodeId node, std::vector<StoredValue> values);
  bool clear(canopen::NodeId node);

  const std::vector<StoredValue>& values(canopen::NodeId node) const;
  const std::string& path() const noexcept { return path_; }
  const std::string& error() const noexcept { return error_; }

 private:
  bool write_file();

  std::string path_;
  std::string error_;
  std::map<canopen::NodeId, std::vector<StoredValue>> records_;
};

std::uint32_t crc32(const std::string& bytes) noexcept;

}  // namespace hip::sim::epos
