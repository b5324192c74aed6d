// firmware/app/param_service.hpp: the controller node's side of the parameter record: what the
// node does at boot with the stored record, and the host protocol's record transfer
// (HostParamControl / HostParamData / ParamReadData in host_protocol.hpp) in its host stage.
//
// Transport: the host protocol, in 6-byte pieces with the byte offset, not an SDO server on the
// controller. The host protocol already owns the controller's one host frame per period (so the
// read-back obeys the same bus budget as the status frames, host_server.hpp), its identifiers lose
// arbitration to every cyclic frame, hipctl and the DBC already speak it, and the record is small
// (param_record.hpp: 1272 bytes, 212 frames, about 0.2 s at one frame per period). An SDO server
// would add a second request/response engine (CiA 301 segmented transfer, toggle bits, aborts) to
// the node for one object.
//
// Boot (boot_parameters): no storage or no committed record -> the compiled-in defaults; a record
// that passes every check -> its parameters; a record that does not -> the compiled-in defaults
// AND motion locked: the node refuses enable (RefusalReason::kParametersRefused) until it boots
// with a valid record, so the controller stays in a mode that cannot move. boot_line() says which.
//
// Upload: begin (arg = record bytes, at most kRecordBytes), data pieces in order from offset 0,
// commit (arg = the same length). The first problem (a piece out of order or beyond the length)
// is kept and is the commit's answer. At commit the record is decoded and checked fully
// (decode_record) and only then stored (ParamStore::store: the other slot, committed last, read
// back). Begin, commit and erase are refused unless the controller is in a mode that cannot move
// (boot, configuring, ready, fault: no drive enabled). The stored record is used from the next
// boot; the running controller keeps its parameters. Storing never erases (the boot did, before
// the cycle: boot_parameters calls ParamStore::prepare) and never holds a pass for long: commit and
// erase (the erase marker, param_store.hpp) start a ParamCommit that step() advances by
// ParamCommit::kWordsPerPass words each pass, and are answered when it ends; meanwhile every other
// record operation is answered busy.
//
// Replies (ControllerReply with command_id 0x68C): result accepted or a RefusalReason; detail bits
// 0-3 the ParamResult, 4-7 the RecordStatus or StoreStatus it names, 8-15 the active fault, 16-31
// a byte count (read: the record's length; a broken upload: the offset where it broke).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "firmware/app/host_protocol.hpp"
#include "firmware/app/param_commit.hpp"
#include "firmware/app/param_storage.hpp"
#include "firmware/app/param_store.hpp"
#include "firmware/control/fault_codes.hpp"
#include "firmware/model/param_record.hpp"
#include "hal/can.hpp"

namespace hip::app {

class HostServer;

enum class ParamResult : std::uint8_t {
  kOk = 0,
  kRecordRefused = 1,  // decode_record refused it (detail bits 4-7: the RecordStatus)
  kTransfer = 2,       // a piece missing, out of order or beyond the announced length
  kNotOpen = 3,        // commit without a begin
  kStoreFailed = 4,    // the medium refused (detail bits 4-7: the StoreStatus)
  kNoRecord = 5,       // read: nothing stored
  kMayMove = 6,        // not in a mode that cannot move: disable first
  kNoStorage = 7,      // this node has no parameter storage
};

struct ParamReplyDetail {
  ParamResult result = ParamResult::kOk;
  std::uint8_t status = 0;  // RecordStatus (kRecordRefused) or StoreStatus (kStoreFailed)
  std::uint8_t fault = 0;
  std::uint16_t bytes = 0;
};

constexpr std::uint32_t pack_param_detail(const ParamReplyDetail& d) noexcept {
  return (std::uint32_t{static_cast<std::uint8_t>(d.result)} & 0xFu) |
         (std::uint32_t{d.status} & 0xFu) << 4 | std::uint32_t{d.fault} << 8 |
         std::uint32_t{d.bytes} << 16;
}
constexpr ParamReplyDetail unpack_param_detail(std::uint32_t v) noexcept {
  return ParamReplyDetail{static_cast<ParamResult>(v & 0xFu),
                          static_cast<std::uint8_t>((v >> 4) & 0xFu),
                          static_cast<std::uint8_t>(v >> 8), static_cast<std::uint16_t>(v >> 16)};
}

constexpr std::string_view param_result_name(ParamResult r) noexcept {
  switch (r) {
    case ParamResult::kOk:
      return "ok";
    case ParamResult::kRecordRefused:
      return "record refused";
    case ParamResult::kTransfer:
      return "upload broken: a piece missing or out of order";
    case ParamResult::kNotOpen:
      return "commit without an upload begin";
    case ParamResult::kStoreFailed:
      return "storing failed";
    case ParamResult::kNoRecord:
      return "no record stored";
    case ParamResult::kMayMove:
      return "drives may be enabled: disable first";
    case ParamResult::kNoStorage:
      return "the controller has no parameter storage";
  }
  return "unknown result";
}

// The host's frames of the transfer (hipctl, the tests).
inline hal::CanFrame param_control_frame(host::ParamOp op, std::uint8_t seq,
                                         std::uint16_t arg) noexcept {
  hal::CanFrame f = host::make_frame(*host::find_message(host::id::kParamControl));
  f.data[0] = static_cast<std::uint8_t>(op);
  f.data[1] = seq;
  f.data[2] = static_cast<std::uint8_t>(arg);
  f.data[3] = static_cast<std::uint8_t>(arg >> 8);
  return f;
}
// The piece of `record` at `offset` (HostParamData, or ParamReadData with `id`).
inline hal::CanFrame param_data_frame(std::span<const std::uint8_t> record, std::size_t offset,
                                      std::uint32_t id = host::id::kParamData) noexcept {
  hal::CanFrame f = host::make_frame(*host::find_message(id));
  f.data[0] = static_cast<std::uint8_t>(offset);
  f.data[1] = static_cast<std::uint8_t>(offset >> 8);
  for (std::size_t i = 0; i < host::kParamChunkBytes && offset + i < record.size(); ++i)
    f.data[2 + i] = record[offset + i];
  return f;
}

struct BootParameters {
  model::Parameters<double> params{};  // what the node is configured with
  LoadResult load{};
  bool has_storage = false;
  bool motion_locked = false;  // a stored record was refused
};

// `defaults`: the compiled-in parameters; `storage` may be null (no storage on this port).
BootParameters boot_parameters(ParamStorage* storage,
                               const model::Parameters<double>& defaults) noexcept;

// One line for the boot log, e.g. "params: record 3 (slot 1) in use", NUL-terminated in `out`.
std::string_view boot_line(const BootParameters& b, std::span<char> out) noexcept;

class ParamService {
 public:
  void attach(ParamStorage* storage, bool motion_locked) noexcept {
    storage_ = storage;
    motion_locked_ = motion_locked;
  }
  bool motion_locked() const noexcept { return motion_locked_; }

  bool upload_open() const noexcept { return open_; }
  bool storing() const noexcept { return answer_pending_; }
  // Once per pass, after the cycle's frames are sent: the running commit's next words, and its
  // answer when it ends.
  void step(control::FaultCode fault, HostServer& host) noexcept;
  static constexpr bool owns(std::uint32_t can_id) noexcept {
    return can_id == host::id::kParamControl || can_id == host::id::kParamData;
  }
  // A host frame of ours (owns(f.id)); `still`: the controller is in a mode that cannot move.
  void decode(const hal::CanFrame& f, bool still, control::FaultCode fault,
              HostServer& host) noexcept;
  // The next read-back piece, if a read is streaming.
  bool next_frame(hal::CanFrame& out) noexcept;
  std::uint64_t stores() const noexcept { return stores_; }

 private:
  void control(const hal::CanFrame& f, bool still, control::FaultCode fault,
               HostServer& host) noexcept;
  void data(const hal::CanFrame& f) noexcept;

  ParamStorage* storage_ = nullptr;
  bool motion_locked_ = false;
  ParamCommit commit_{};
  std::uint8_t commit_seq_ = 0;  // the request the running commit answers
  bool answer_pending_ = false;
  model::RecordBytes rx_{};
  bool open_ = false;
  std::size_t expected_ = 0, received_ = 0;
  bool broken_ = false;
  std::size_t broken_at_ = 0;
  model::RecordBytes tx_{};
  std::size_t tx_len_ = 0, tx_off_ = 0;
  std::uint64_t stores_ = 0;
};

}  // namespace hip::app
