// hal/linux/python_can_codec.cpp: the python-can udp_multicast datagram with msgpack-cxx.
#include "hal/linux/python_can_codec.hpp"

#include <algorithm>
#include <cstring>
#include <msgpack.hpp>
#include <string_view>

namespace hip::hal {

namespace {

// A msgpack-cxx output stream over a caller's buffer; remembers overflow instead of growing.
struct FixedStream {
  std::span<std::uint8_t> buf;
  std::size_t size = 0;
  bool overflow = false;
  void write(const char* p, std::size_t n) {
    if (overflow || size + n > buf.size()) {
      overflow = true;
      return;
    }
    std::memcpy(buf.data() + size, p, n);
    size += n;
  }
};

enum class Key : std::uint8_t {
  kOther,
  kTimestamp,
  kArbitrationId,
  kIsExtended,
  kIsRemote,
  kIsError,
  kDlc,
  kData,
  kIsFd
};

Key key_of(std::string_view s) noexcept {
  if (s == "timestamp") return Key::kTimestamp;
  if (s == "arbitration_id") return Key::kArbitrationId;
  if (s == "is_extended_id") return Key::kIsExtended;
  if (s == "is_remote_frame") return Key::kIsRemote;
  if (s == "is_error_frame") return Key::kIsError;
  if (s == "dlc") return Key::kDlc;
  if (s == "data") return Key::kData;
  if (s == "is_fd") return Key::kIsFd;
  return Key::kOther;
}

// Reads the top-level map's values for the keys we know; nested values are skipped.
struct Visitor : msgpack::null_visitor {
  int depth = 0;  // container nesting: 1 = inside the top-level map
  bool in_key = false;
  bool top_is_map = false;
  bool bad = false;
  Key key = Key::kOther;
  std::uint64_t id = 0, dlc = 0;
  double timestamp = 0.0;
  bool ext = false, rtr = false, err = false, fd = false;
  std::array<std::uint8_t, 64> data{};
  std::size_t data_len = 0;
  unsigned seen = 0;  // bit per required key

  void init() { *this = Visitor{}; }
  bool top_value() const { return depth == 1 && !in_key; }
  void mark(Key k) { seen |= 1u << static_cast<unsigned>(k); }

  bool visit_str(const char* v, std::uint32_t n) {
    if (depth == 1 && in_key) key = key_of(std::string_view(v, n));
    return true;
  }
  bool visit_boolean(bool v) {
    if (!top_value()) return true;
    switch (key) {
      case Key::kIsExtended:
        ext = v;
        mark(key);
        break;
      case Key::kIsRemote:
        rtr = v;
        mark(key);
        break;
      case Key::kIsError:
        err = v;
        mark(key);
        break;
      case Key::kIsFd:
        fd = v;
        mark(key);
        break;
      default:
        break;
    }
    return true;
  }
  bool visit_positive_integer(std::uint64_t v) {
    if (!top_value()) return true;
    if (key == Key::kArbitrationId) {
      id = v;
      mark(key);
    } else if (key == Key::kDlc) {
      dlc = v;
      mark(key);
    } else if (key == Key::kTimestamp) {
      timestamp = static_cast<double>(v);
      mark(key);
    }
    return true;
  }
  bool visit_negative_integer(std::int64_t) {
    if (top_value() && (key == Key::kArbitrationId || key == Key::kDlc)) bad = true;
    return true;
  }
  bool visit_float64(double v) {
    if (top_value() && key == Key::kTimestamp) {
      timestamp = v;
      mark(key);
    }
    return true;
  }
  bool visit_float32(float v) { return visit_float64(v); }
  bool visit_bin(const char* v, std::uint32_t n) {
    if (top_value() && key == Key::kData) {
      if (n > data.size()) {
        bad = true;
        return true;
      }
      std::memcpy(data.data(), v, n);
      data_len = n;
      mark(key);
    }
    return true;
  }
  bool start_map(std::uint32_t) {
    if (depth == 0) top_is_map = true;
    ++depth;
    return true;
  }
  bool end_map() {
    --depth;
    return true;
  }
  bool start_array(std::uint32_t) {
    // python-can never sends arrays at the top level; inside the map an array would be a data
    // field packed without use_bin_type, which python-can 4.1 does not produce.
    ++depth;
    return true;
  }
  bool end_array() {
    --depth;
    return true;
  }
  bool start_map_key() {
    in_key = true;
    if (depth == 1) key = Key::kOther;
    return true;
  }
  bool end_map_key() {
    in_key = false;
    return true;
  }
  void parse_error(std::size_t, std::size_t) { bad = true; }
  void insufficient_bytes(std::size_t, std::size_t) { bad = true; }
};

// msgpack-cxx's parse() builds a fresh parser context (and its stack vector) per call; one
// context per thread, re-initialised per datagram, keeps its stack capacity: after the first
// datagram, decoding allocates nothing.
struct Parser : msgpack::v2::detail::context<Parser> {
  Visitor v;
  Visitor& visitor() { return v; }
};

}  // namespace

std::size_t encode_python_can(const CanFrame& frame, double timestamp,
                              std::span<std::uint8_t> buffer) noexcept {
  if (!frame.valid() || frame.len > 8) return 0;
  FixedStream out{buffer};
  msgpack::packer<FixedStream> pk(out);
  const std::size_t n = frame.rtr ? 0 : frame.len;
  pk.pack_map(11);
  pk.pack(std::string_view("timestamp"));
  pk.pack_double(timestamp);
  pk.pack(std::string_view("arbitration_id"));
  pk.pack(frame.id);
  pk.pack(std::string_view("is_extended_id"));
  pk.pack(frame.extended);
  pk.pack(std::string_view("is_remote_frame"));
  pk.pack(frame.rtr);
  pk.pack(std::string_view("is_error_frame"));
  pk.pack(false);
  pk.pack(std::string_view("channel"));
  pk.pack_nil();
  pk.pack(std::string_view("dlc"));
  pk.pack(frame.len);
  pk.pack(std::string_view("data"));
  pk.pack_bin(static_cast<std::uint32_t>(n));
  pk.pack_bin_body(reinterpret_cast<const char*>(frame.data.data()), static_cast<std::uint32_t>(n));
  pk.pack(std::string_view("is_fd"));
  pk.pack(false);
  pk.pack(std::string_view("bitrate_switch"));
  pk.pack(false);
  pk.pack(std::string_view("error_state_indicator"));
  pk.pack(false);
  return out.overflow ? 0 : out.size;
}

DecodeStatus decode_python_can(std::span<const std::uint8_t> datagram,
                               PythonCanMessage& out) noexcept {
  thread_local Parser parser;
  parser.init();
  const Visitor& v = parser.v;
  std::size_t off = 0;
  msgpack::parse_return ret;
  try {  // msgpack-cxx reports some limits by exception; none may escape a noexcept call
    ret = parser.execute(reinterpret_cast<const char*>(datagram.data()), datagram.size(), off);
  } catch (...) {
    return DecodeStatus::kMalformed;
  }
  const bool ok = ret == msgpack::PARSE_SUCCESS;
  if (!ok || v.bad || !v.top_is_map || off != datagram.size()) return DecodeStatus::kMalformed;
  const unsigned required = (1u << static_cast<unsigned>(Key::kArbitrationId)) |
                            (1u << static_cast<unsigned>(Key::kIsExtended)) |
                            (1u << static_cast<unsigned>(Key::kIsRemote)) |
                            (1u << static_cast<unsigned>(Key::kDlc)) |
                            (1u << static_cast<unsigned>(Key::kData));
  if ((v.seen & required) != required) return DecodeStatus::kMissingField;
  out = PythonCanMessage{};
  out.timestamp = v.timestamp;
  out.is_error_frame = v.err;
  out.is_fd = v.fd;
  if (v.fd) return DecodeStatus::kOk;  // the caller skips FD frames; no classical fields to check
  if (v.id > (v.ext ? kExtIdMask : kStdIdMask) || v.dlc > 8 || (!v.rtr && v.data_len != v.dlc)) {
    if (!v.err) return DecodeStatus::kBadValue;
  }
  out.frame.id = static_cast<std::uint32_t>(v.id) & (v.ext ? kExtIdMask : kStdIdMask);
  out.frame.extended = v.ext;
  out.frame.rtr = v.rtr;
  out.frame.len = static_cast<std::uint8_t>(std::min<std::uint64_t>(v.dlc, 8));
  if (!v.rtr)
    std::copy_n(v.data.begin(), std::min<std::size_t>(v.data_len, 8), out.frame.data.begin());
  return DecodeStatus::kOk;
}

}  // namespace hip::hal
