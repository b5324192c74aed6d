// firmware/app/host_frame_check.hpp: what makes a host frame deliberate, and the gate that
// refuses and counts every other frame in the host protocol's identifier range before anything
// decodes it (host_protocol.hpp is the table).
//
// Check byte. Every host->controller message with a `check` signal (its last byte) carries
// CRC-8/AUTOSAR over the identifier (two bytes, little-endian) and the payload bytes before the
// check: polynomial 0x2F, initial value 0xFF, final XOR 0xFF, no reflection (AUTOSAR Specification
// of CRC Routines, "8-bit 0x2F polynomial CRC calculation", check value 0xDF for "123456789").
// Why this one: it is the CRC AUTOSAR's end-to-end protection uses for exactly this job on CAN
// (E2E profile 2: a data identifier and a counter under an 8-bit CRC), and polynomial 0x2F keeps
// Hamming distance 4 (every error of 1 to 3 bits detected) up to 119 data bits (Koopman's CRC
// polynomial tables), which covers the at most 16 + 56 bits here. The identifier is inside the CRC,
// so a payload that is right for one message is wrong for every other identifier. A frame of random
// bytes passes with probability 1/256; together with the exact length and the value checks of
// the decoder, random traffic in the host range practically never becomes a command.
//
// Sequence. Every checked frame carries `seq`; the client numbers its frames. A checked frame
// whose seq equals the seq of the last frame admitted on the same identifier is a repeat and is
// refused (CAN itself can deliver a frame twice: a receiver that sees an error in the last bit of
// the end of frame keeps the frame while the sender, seeing the error flag, sends it again;
// ISO 11898-1 "double reception"). The emergency stop is the exception, the rule being: an
// emergency stop with a valid check byte is always accepted, from any client, with any seq.
//
// Upload pieces (HostTableTime, HostTablePose, HostParamData) have no check byte (they are full):
// they count only between a checked begin and a checked finish / commit, in order by their row or
// offset, and the parameter record carries its own CRC-32; a stray or junk piece breaks that
// upload (the finish is refused) and moves nothing. Pieces outside an upload are counted
// (stray_pieces).
//
// Counting (StatusLink, StatusRefusals): every frame in the host range that is not admitted is
// counted under exactly one reason, in this order: extended identifier, remote frame, identifier
// that no host->controller message has, wrong length, wrong check byte, repeated seq. Refused
// frames get no reply (a reply to noise would only add traffic, and their seq is not to be
// trusted), except the repeat, which is answered so the client that sent it learns why.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "firmware/app/host_protocol.hpp"
#include "hal/can.hpp"

namespace hip::app::host {

namespace detail {
consteval std::array<std::uint8_t, 256> crc8_table() {
  std::array<std::uint8_t, 256> t{};
  for (unsigned i = 0; i < 256; ++i) {
    unsigned c = i;
    for (int b = 0; b < 8; ++b) c = (c & 0x80u) ? ((c << 1) ^ 0x2Fu) & 0xFFu : (c << 1) & 0xFFu;
    t[i] = static_cast<std::uint8_t>(c);
  }
  return t;
}
inline constexpr std::array<std::uint8_t, 256> kCrc8Table = crc8_table();
}  // namespace detail

// CRC-8/AUTOSAR (poly 0x2F, init 0xFF, xorout 0xFF) over `bytes`, continuing from `crc` (the
// register before the final XOR; start with 0xFF).
constexpr std::uint8_t crc8_update(std::uint8_t crc, const std::uint8_t* bytes,
                                   std::size_t n) noexcept {
  for (std::size_t i = 0; i < n; ++i) crc = detail::kCrc8Table[crc ^ bytes[i]];
  return crc;
}

// The check byte of a frame: identifier (little-endian, two bytes) then data[0..check_byte).
constexpr std::uint8_t frame_check(std::uint32_t id, const std::uint8_t* data,
                                   std::size_t check_byte) noexcept {
  const std::uint8_t idb[2] = {static_cast<std::uint8_t>(id & 0xFF),
                               static_cast<std::uint8_t>((id >> 8) & 0x07)};
  return static_cast<std::uint8_t>(crc8_update(crc8_update(0xFF, idb, 2), data, check_byte) ^ 0xFF);
}

// The `check` signal of a message, or nullptr (controller messages and upload pieces).
constexpr const Signal* check_signal(const Message& m) noexcept { return find_signal(m, "check"); }

// Sets the check byte of a host frame whose message has one (its other fields already written);
// other frames are left as they are. Every sender calls this last, after the seq is set.
constexpr void seal(hal::CanFrame& f) noexcept {
  const Message* m = find_message(f.id);
  if (m == nullptr) return;
  const Signal* c = check_signal(*m);
  if (c == nullptr || c->start_byte >= f.len) return;
  f.data[c->start_byte] = frame_check(f.id, f.data.data(), c->start_byte);
}

enum class Admission : std::uint8_t {
  kAdmitted = 0,  // a checked frame with a fresh seq, or an upload piece
  kExtended,
  kRemote,
  kUnknownId,
  kWrongLength,
  kBadCheck,
  kDuplicate,
};

struct GateCounters {
  std::uint64_t admitted = 0;
  std::uint64_t extended = 0, remote = 0, unknown_id = 0, wrong_length = 0, bad_check = 0,
                duplicate = 0;
  std::uint64_t stray_pieces = 0;  // upload pieces outside an upload (counted by the decoders)
  std::uint64_t refused() const noexcept {
    return extended + remote + unknown_id + wrong_length + bad_check + duplicate;
  }
};

// The gate in front of the host decoders. Fixed size, no heap (the MCU runs it in its cycle).
class HostFrameGate {
 public:
  // `f` is in the host range (host_frame_tap.hpp). Counts the refusal, or remembers the seq.
  Admission admit(const hal::CanFrame& f) noexcept {
    if (f.extended) return refuse(Admission::kExtended, counters_.extended);
    if (f.rtr) return refuse(Admission::kRemote, counters_.remote);
    const Message* m = find_message(f.id);
    if (m == nullptr || m->sender != Node::kHost)
      return refuse(Admission::kUnknownId, counters_.unknown_id);
    if (f.len != m->length) return refuse(Admission::kWrongLength, counters_.wrong_length);
    const Signal* c = check_signal(*m);
    if (c != nullptr) {
      if (f.data[c->start_byte] != frame_check(f.id, f.data.data(), c->start_byte))
        return refuse(Admission::kBadCheck, counters_.bad_check);
      const Signal* s = find_signal(*m, "seq");
      const std::uint8_t seq = s ? f.data[s->start_byte] : 0;
      const std::size_t k = slot(f.id);
      const bool estop =
          f.id == id::kCommand && f.data[0] == static_cast<std::uint8_t>(Command::kEmergencyStop);
      if (seen_[k] && last_seq_[k] == seq && !estop)
        return refuse(Admission::kDuplicate, counters_.duplicate);
      seen_[k] = true;
      last_seq_[k] = seq;
      last_seq_any_ = seq;
    }
    ++counters_.admitted;
    return Admission::kAdmitted;
  }
  void count_stray_piece() noexcept { ++counters_.stray_pieces; }

  const GateCounters& counters() const noexcept { return counters_; }
  std::uint8_t last_seq() const noexcept { return last_seq_any_; }

 private:
  static constexpr std::size_t kSlots = 0x10;  // host->controller identifiers 0x680-0x68F
  static_assert(
      [] {
        for (const Message& m : kMessages)
          if (m.sender == Node::kHost && (m.id < id::kCommand || m.id >= id::kCommand + kSlots))
            return false;
        return true;
      }(),
      "host->controller identifiers are 0x680-0x68F");
  static constexpr std::size_t slot(std::uint32_t id) noexcept {
    return (id - id::kCommand) & (kSlots - 1);
  }
  Admission refuse(Admission why, std::uint64_t& counter) noexcept {
    ++counter;
    return why;
  }
  std::array<bool, kSlots> seen_{};
  std::array<std::uint8_t, kSlots> last_seq_{};
  std::uint8_t last_seq_any_ = 0;
  GateCounters counters_{};
};

}  // namespace hip::app::host
