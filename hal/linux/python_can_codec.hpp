// hal/linux/python_can_codec.hpp: one CAN frame as a python-can 4.1 udp_multicast datagram.
// python-can's can/interfaces/udp_multicast/utils.py pack_message() sends
//   msgpack.packb({"timestamp": float, "arbitration_id": int, "is_extended_id": bool,
//                  "is_remote_frame": bool, "is_error_frame": bool, "channel": None|str,
//                  "dlc": int, "data": bytes, "is_fd": bool, "bitrate_switch": bool,
//                  "error_state_indicator": bool}, use_bin_type=True)
// We write the same map in the same key order with the same types (float64, smallest ints,
// bin for data, nil channel), so our datagrams are byte-identical to python-can's for the
// same message, and read any key order. msgpack-cxx does the encoding (packer over a fixed
// buffer) and the decoding (its SAX-style parse with a visitor): neither allocates.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "hal/can.hpp"

namespace hip::hal {

inline constexpr std::size_t kPythonCanMaxDatagram = 256;  // a classical frame needs ~170 bytes

struct PythonCanMessage {
  CanFrame frame;          // data/remote frame (timestamp unused here)
  double timestamp = 0.0;  // seconds; python-can puts time.time() of the message here
  bool is_error_frame = false;
  bool is_fd = false;  // CAN FD frames are not for the classical CanBus: callers skip them
};

// Returns the datagram length, or 0 if the buffer is too small or the frame invalid.
std::size_t encode_python_can(const CanFrame& frame, double timestamp,
                              std::span<std::uint8_t> buffer) noexcept;

enum class DecodeStatus : std::uint8_t { kOk, kMalformed, kMissingField, kBadValue };

// Parses one datagram. kMissingField when arbitration_id, is_extended_id, is_remote_frame,
// dlc or data are absent; kBadValue when the id, dlc or data length do not fit a frame.
DecodeStatus decode_python_can(std::span<const std::uint8_t> datagram,
                               PythonCanMessage& out) noexcept;

}  // namespace hip::hal
