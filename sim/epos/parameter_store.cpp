// sim/epos/parameter_store.cpp: see parameter_store.hpp.
#include "sim/epos/parameter_store.hpp"

#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <sstream>

#include "hal/linux/text_file.hpp"
#include "sim/epos/object_dictionary.hpp"

namespace hip::sim::epos {

namespace {
constexpr const char* kHeader = "epos-sim parameter store 1";
}  // namespace

std::uint32_t crc32(const std::string& bytes) noexcept {
  // CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320), bit by bit: the file is small.
  std::uint32_t c = 0xFFFFFFFFu;
  for (const char ch : bytes) {
    c ^= static_cast<std::uint8_t>(ch);
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return ~c;
}

const std::vector<StoredValue>& ParameterStore::values(canopen::NodeId node) const {
  static const std::vector<StoredValue> kNone;
  const auto it = records_.find(node);
  return it == records_.end() ? kNone : it->second;
}

std::string ParameterStore::load() {
  records_.clear();
  if (path_.empty()) return {};
  struct stat st {};
  if (::stat(path_.c_str(), &st) != 0) return {};  // no file yet: nothing stored
  const hal::TextFileResult f = hal::read_text_file(path_, "parameter store");
  if (!f) return f.error;
  auto bad = [&](int line, const std::string& what) {
    return fmt::format("parameter store '{}': line {}: {}", path_, line, what);
  };
  const std::string& text = f.text;
  const std::size_t last = text.rfind("crc32 ");
  if (last == std::string::npos || (last != 0 && text[last - 1] != '\n')) {
    return fmt::format("parameter store '{}': no crc32 line at the end (truncated or not a store)",
                       path_);
  }
  unsigned long stated = 0;
  {
    std::string tail = text.substr(last + 6);
    while (!tail.empty() && (tail.back() == '\n' || tail.back() == '\r')) tail.pop_back();
    char* end = nullptr;
    stated = std::strtoul(tail.c_str(), &end, 16);
    if (tail.empty() || end == nullptr || *end != '\0') {
      return fmt::format("parameter store '{}': crc32 line '{}' is not a hex number", path_, tail);
    }
  }
  const std::uint32_t actual = crc32(text.substr(0, last));
  if (actual != stated) {
    return fmt::format(
        "parameter store '{}': CRC mismatch (file says 0x{:08X}, contents give 0x{:08X}): corrupt",
        path_, static_cast<std::uint32_t>(stated), actual);
  }
  std::istringstream in(text.substr(0, last));
  std::string line;
  int n = 0;
  const ObjectDictionary od(1);
  std::map<canopen::NodeId, std::vector<StoredValue>> records;
  while (std::getline(in, line)) {
    ++n;
    if (n == 1) {
      if (line != kHeader) return bad(1, fmt::format("expected '{}'", kHeader));
      continue;
    }
    unsigned node = 0, index = 0, sub = 0;
    long long value = 0;
    char tail = 0;
    if (std::sscanf(line.c_str(), "node %u 0x%4x:%2x %lld %c", &node, &index, &sub, &value,
                    &tail) != 4) {
      return bad(n, "expected `node N 0xINDEX:SUB VALUE`");
    }
    if (node < 1 || node > canopen::kMaxNodeId)
      return bad(n, fmt::format("node {} is not 1..127", node));
    const int row = od.row(static_cast<std::uint16_t>(index), static_cast<std::uint8_t>(sub));
    if (row < 0)
      return bad(n, fmt::format("object 0x{:04X}:{:02X} does not exist on the drive", index, sub));
    const Entry& e = od.entry(row);
    if (e.access != Access::kRw)
      return bad(n, fmt::format("object 0x{:04X}:{:02X} is not writable", index, sub));
    if (ObjectDictionary::check_range(e, value) != canopen::SdoAbort::kNone) {
      return bad(n, fmt::format("value {} out of range for 0x{:04X}:{:02X}", value, index, sub));
    }
    records[static_cast<canopen::NodeId>(node)].push_back(
        {{static_cast<std::uint16_t>(index), static_cast<std::uint8_t>(sub)}, value});
  }
  if (n == 0) return bad(1, fmt::format("expected '{}'", kHeader));
  records_ = std::move(records);
  return {};
}

bool ParameterStore::write_file() {
  if (path_.empty()) return true;
  std::string body = std::string(kHeader) + "\n";
  for (const auto& [node, values] : records_) {
    for (const StoredValue& v : values) {
      body +=
          fmt::format("node {} 0x{:04X}:{:02X} {}\n", node, v.object.index, v.object.sub, v.value);
    }
  }
  body += fmt::format("crc32 0x{:08X}\n", crc32(body));
  const std::string tmp = path_ + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr) {
    error_ = fmt::format("parameter store '{}': cannot write {}", path_, tmp);
    return false;
  }
  const bool written = std::fwrite(body.data(), 1, body.size(), f) == body.size() &&
                       std::fflush(f) == 0 && ::fsync(::fileno(f)) == 0;
  const bool closed = std::fclose(f) == 0;
  if (!written || !closed || std::rename(tmp.c_str(), path_.c_str()) != 0) {
    std::remove(tmp.c_str());
    error_ = fmt::format("parameter store '{}': writing failed", path_);
    return false;
  }
  return true;
}

bool ParameterStore::save(canopen::NodeId node, std::vector<StoredValue> values) {
  const auto before = records_;
  records_[node] = std::move(values);
  if (write_file()) return true;
  records_ = before;
  return false;
}

bool ParameterStore::clear(canopen::NodeId node) {
  const auto before = records_;
  records_.erase(node);
  if (write_file()) return true;
  records_ = before;
  return false;
}

}  // namespace hip::sim::epos
