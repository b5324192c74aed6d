// firmware/canopen/cia301.hpp: CiA 301 protocol constants, defined once and used by both sides of
// the bus (the controller's master in firmware/canopen and the EPOS4 emulator in sim/epos).
// COB-IDs (CiA 301 7.3.5, predefined connection set), NMT commands and states, SDO command
// specifiers (CiA 301 7.2.4.3) and SDO abort codes (CiA 301 7.2.4.3.17).
#pragma once

#include <cstdint>
#include <string_view>

namespace hip::canopen {

using NodeId = std::uint8_t;  // 1..127
inline constexpr NodeId kMaxNodeId = 127;

// Function codes of the predefined connection set (COB-ID = base + node id).
namespace cob {
inline constexpr std::uint32_t kNmt = 0x000;
inline constexpr std::uint32_t kSync = 0x080;
inline constexpr std::uint32_t kEmcy = 0x080;   // + node id
inline constexpr std::uint32_t kTpdo1 = 0x180;  // + node id (drive -> master)
inline constexpr std::uint32_t kRpdo1 = 0x200;  // + node id (master -> drive)
inline constexpr std::uint32_t kTpdo2 = 0x280;
inline constexpr std::uint32_t kRpdo2 = 0x300;
inline constexpr std::uint32_t kTpdo3 = 0x380;
inline constexpr std::uint32_t kRpdo3 = 0x400;
inline constexpr std::uint32_t kTpdo4 = 0x480;
inline constexpr std::uint32_t kRpdo4 = 0x500;
inline constexpr std::uint32_t kSdoTx = 0x580;      // server -> client, + node id
inline constexpr std::uint32_t kSdoRx = 0x600;      // client -> server, + node id
inline constexpr std::uint32_t kHeartbeat = 0x700;  // + node id

constexpr std::uint32_t tpdo(int n, NodeId node) { return 0x180u + 0x100u * (n - 1) + node; }
constexpr std::uint32_t rpdo(int n, NodeId node) { return 0x200u + 0x100u * (n - 1) + node; }
inline constexpr std::uint32_t kPdoInvalidBit = 0x80000000u;  // bit 31 of 14xx/18xx:01
inline constexpr std::uint32_t kPdoNoRtrBit = 0x40000000u;    // bit 30 of 18xx:01
}  // namespace cob

// NMT command specifiers (first byte of an NMT frame [cs, node], node 0 = all).
enum class NmtCommand : std::uint8_t {
  kStart = 0x01,
  kStop = 0x02,
  kEnterPreOperational = 0x80,
  kResetNode = 0x81,
  kResetCommunication = 0x82,
};

// NMT states as carried in heartbeat / boot-up frames.
enum class NmtState : std::uint8_t {
  kBootUp = 0x00,
  kStopped = 0x04,
  kOperational = 0x05,
  kPreOperational = 0x7F,
};

// SDO command specifiers (byte 0).
namespace sdo {
// client -> server
inline constexpr std::uint8_t kDownloadInitiate = 0x20;  // ccs=1; | e(0x02) | s(0x01) | n<<2
inline constexpr std::uint8_t kDownloadExpedited4 = 0x23;
inline constexpr std::uint8_t kDownloadExpedited3 = 0x27;
inline constexpr std::uint8_t kDownloadExpedited2 = 0x2B;
inline constexpr std::uint8_t kDownloadExpedited1 = 0x2F;
inline constexpr std::uint8_t kDownloadSegmentedInitiate = 0x21;  // size indicated, bytes 4-7
inline constexpr std::uint8_t kDownloadSegment = 0x00;            // | t<<4 | n<<1 | c
inline constexpr std::uint8_t kUploadInitiate = 0x40;
inline constexpr std::uint8_t kUploadSegment = 0x60;  // | t<<4
inline constexpr std::uint8_t kAbort = 0x80;
// server -> client
inline constexpr std::uint8_t kDownloadInitiateResponse = 0x60;
inline constexpr std::uint8_t kDownloadSegmentResponse = 0x20;  // | t<<4
inline constexpr std::uint8_t kUploadExpedited4 = 0x43;
inline constexpr std::uint8_t kUploadExpedited3 = 0x47;
inline constexpr std::uint8_t kUploadExpedited2 = 0x4B;
inline constexpr std::uint8_t kUploadExpedited1 = 0x4F;
inline constexpr std::uint8_t kUploadSegmentedInitiate = 0x41;  // size in bytes 4-7
inline constexpr std::uint8_t kUploadSegmentResponse = 0x00;    // | t<<4 | n<<1 | c

inline constexpr std::uint8_t kToggleBit = 0x10;
inline constexpr std::uint8_t kLastSegmentBit = 0x01;
inline constexpr int kSegmentPayload = 7;
}  // namespace sdo

// SDO abort codes.
enum class SdoAbort : std::uint32_t {
  kNone = 0,
  kToggleNotAlternated = 0x05030000,
  kTimeout = 0x05040000,
  kBadCommand = 0x05040001,
  kOutOfMemory = 0x05040005,
  kUnsupportedAccess = 0x06010000,
  kWriteOnly = 0x06010001,
  kReadOnly = 0x06010002,
  kNoObject = 0x06020000,
  kNotMappable = 0x06040041,
  kPdoLength = 0x06040042,
  kParameterIncompatible = 0x06040043,
  kInternalIncompatibility = 0x06040047,
  kHardware = 0x06060000,
  kTypeLength = 0x06070010,
  kTooLong = 0x06070012,
  kTooShort = 0x06070013,
  kNoSubindex = 0x06090011,
  kRange = 0x06090030,
  kTooHigh = 0x06090031,
  kTooLow = 0x06090032,
  kGeneral = 0x08000000,
  kCannotStore = 0x08000020,
  kLocalControl = 0x08000021,
  kDeviceState = 0x08000022,
};

constexpr std::string_view sdo_abort_name(SdoAbort a) noexcept {
  switch (a) {
    case SdoAbort::kNone:
      return "none";
    case SdoAbort::kToggleNotAlternated:
      return "toggle bit not alternated";
    case SdoAbort::kTimeout:
      return "SDO protocol timed out";
    case SdoAbort::kBadCommand:
      return "command specifier not valid or unknown";
    case SdoAbort::kOutOfMemory:
      return "out of memory";
    case SdoAbort::kUnsupportedAccess:
      return "unsupported access to an object";
    case SdoAbort::kWriteOnly:
      return "attempt to read a write-only object";
    case SdoAbort::kReadOnly:
      return "attempt to write a read-only object";
    case SdoAbort::kNoObject:
      return "object does not exist in the object dictionary";
    case SdoAbort::kNotMappable:
      return "object cannot be mapped to the PDO";
    case SdoAbort::kPdoLength:
      return "number and length of mapped objects exceed PDO length";
    case SdoAbort::kParameterIncompatible:
      return "general parameter incompatibility";
    case SdoAbort::kInternalIncompatibility:
      return "general internal incompatibility in the device";
    case SdoAbort::kHardware:
      return "access failed due to a hardware error";
    case SdoAbort::kTypeLength:
      return "data type does not match, length does not match";
    case SdoAbort::kTooLong:
      return "data type does not match, length too high";
    case SdoAbort::kTooShort:
      return "data type does not match, length too low";
    case SdoAbort::kNoSubindex:
      return "sub-index does not exist";
    case SdoAbort::kRange:
      return "value range of parameter exceeded";
    case SdoAbort::kTooHigh:
      return "value of parameter written too high";
    case SdoAbort::kTooLow:
      return "value of parameter written too low";
    case SdoAbort::kGeneral:
      return "general error";
    case SdoAbort::kCannotStore:
      return "data cannot be transferred or stored";
    case SdoAbort::kLocalControl:
      return "data cannot be stored because of local control";
    case SdoAbort::kDeviceState:
      return "data cannot be stored in the present device state";
  }
  return "unknown abort code";
}

// Consumer heartbeat entry (1016:xx): node id in bits 16..23, time in ms in bits 0..15.
constexpr std::uint32_t consumer_heartbeat_entry(NodeId node, std::uint16_t ms) {
  return (std::uint32_t{node} << 16) | ms;
}

}  // namespace hip::canopen
