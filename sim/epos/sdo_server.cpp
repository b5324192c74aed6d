// sim/epos/sdo_server.cpp: SDO server protocol engine (CiA 301 7.2.4.3): command specifiers,
// toggle handling, size checks and abort replies.
#include "sim/epos/sdo_server.hpp"

#include <algorithm>

namespace hip::sim::epos {

using canopen::SdoAbort;
namespace sdo = canopen::sdo;

namespace {
std::uint16_t mux_index(std::span<const std::uint8_t> d) {
  return static_cast<std::uint16_t>(d[1] | (d[2] << 8));
}
SdoServer::Payload reply(std::uint8_t cmd, std::uint16_t index, std::uint8_t sub) {
  return {cmd,
          static_cast<std::uint8_t>(index & 0xFF),
          static_cast<std::uint8_t>(index >> 8),
          sub,
          0,
          0,
          0,
          0};
}
}  // namespace

SdoServer::Payload SdoServer::abort_payload(std::uint16_t index, std::uint8_t sub, SdoAbort code) {
  Payload p = reply(sdo::kAbort, index, sub);
  const auto c = static_cast<std::uint32_t>(code);
  for (int i = 0; i < 4; ++i) p[4 + i] = static_cast<std::uint8_t>(c >> (8 * i));
  return p;
}

SdoServer::Payload SdoServer::abort(std::uint16_t index, std::uint8_t sub, SdoAbort code) {
  state_ = State::kIdle;
  last_abort_ = code;
  return abort_payload(index, sub, code);
}

std::optional<SdoServer::Payload> SdoServer::on_request(std::span<const std::uint8_t> data,
                                                        hal::Nanos now) {
  if (data.size() != 8) {  // CiA 301: SDO frames always carry 8 bytes
    ++ignored_;
    return std::nullopt;
  }
  const std::uint8_t ccs = data[0] >> 5;
  switch (ccs) {
    case 0:
      return download_segment(data, now);
    case 1:
      return initiate_download(data, now);
    case 2:
      return initiate_upload(data, now);
    case 3:
      return upload_segment(data, now);
    case 4:  // abort from the client: end the transfer silently
      state_ = State::kIdle;
      return std::nullopt;
    default:  // 5 block upload, 6 block download, 7 undefined
      return abort(mux_index(data), data[3], SdoAbort::kBadCommand);
  }
}

std::optional<SdoServer::Payload> SdoServer::poll(hal::Nanos now) {
  if (state_ != State::kIdle && now - last_activity_ > kTimeout) {
    return abort(index_, sub_, SdoAbort::kTimeout);
  }
  return std::nullopt;
}

SdoAbort SdoServer::commit_write(std::uint16_t index, std::uint8_t sub,
                                 std::span<const std::uint8_t> bytes) {
  std::int64_t value = 0;
  SdoAbort a = od_.check_write(index, sub, bytes, value);
  if (a != SdoAbort::kNone) return a;
  const int row = od_.row(index, sub);
  const Entry& e = od_.entry(row);
  a = hook_.validate_write(e, value);
  if (a != SdoAbort::kNone) return a;
  od_.set_row(row, value);
  hook_.after_write(e, value);
  return SdoAbort::kNone;
}

SdoServer::Payload SdoServer::initiate_download(std::span<const std::uint8_t> d, hal::Nanos now) {
  const std::uint16_t index = mux_index(d);
  const std::uint8_t sub = d[3];
  const bool expedited = d[0] & 0x02;
  const bool size_indicated = d[0] & 0x01;
  state_ = State::kIdle;  // a new initiate ends whatever was in progress

  const int row = od_.row(index, sub);
  if (row < 0)
    return abort(index, sub, od_.has_index(index) ? SdoAbort::kNoSubindex : SdoAbort::kNoObject);
  const Entry& e = od_.entry(row);
  if (e.access == Access::kRo || e.access == Access::kConst)
    return abort(index, sub, SdoAbort::kReadOnly);

  if (expedited) {
    std::size_t n =
        size_indicated ? 4u - ((d[0] >> 2) & 0x03) : std::min<std::size_t>(4, value_size(e));
    const SdoAbort a = commit_write(index, sub, d.subspan(4, n));
    if (a != SdoAbort::kNone) return abort(index, sub, a);
    return reply(sdo::kDownloadInitiateResponse, index, sub);
  }
  // Segmented: the size, when indicated, is checked against the object up front.
  indicated_size_.reset();
  if (size_indicated) {
    const std::size_t size = d[4] | (d[5] << 8) | (d[6] << 16) | (std::size_t{d[7]} << 24);
    if (size > value_size(e)) return abort(index, sub, SdoAbort::kTooLong);
    if (size < value_size(e)) return abort(index, sub, SdoAbort::kTooShort);
    indicated_size_ = size;
  }
  state_ = State::kDownload;
  index_ = index;
  sub_ = sub;
  toggle_ = false;
  buffer_.clear();
  last_activity_ = now;
  return reply(sdo::kDownloadInitiateResponse, index, sub);
}

SdoServer::Payload SdoServer::download_segment(std::span<const std::uint8_t> d, hal::Nanos now) {
  if (state_ != State::kDownload) return abort(index_, sub_, SdoAbort::kBadCommand);
  const bool t = d[0] & sdo::kToggleBit;
  if (t != toggle_) return abort(index_, sub_, SdoAbort::kToggleNotAlternated);
  const std::size_t n = 7u - ((d[0] >> 1) & 0x07);
  const bool last = d[0] & sdo::kLastSegmentBit;
  if (buffer_.size() + n > kMaxDownload ||
      (indicated_size_ && buffer_.size() + n > *indicated_size_)) {
    return abort(index_, sub_, SdoAbort::kTooLong);
  }
  buffer_.insert(buffer_.end(), d.begin() + 1, d.begin() + 1 + static_cast<std::ptrdiff_t>(n));
  last_activity_ = now;
  const Payload ok = reply(
      static_cast<std::uint8_t>(sdo::kDownloadSegmentResponse | (t ? sdo::kToggleBit : 0)), 0, 0);
  toggle_ = !toggle_;
  if (!last) return ok;
  if (indicated_size_ && buffer_.size() < *indicated_size_)
    return abort(index_, sub_, SdoAbort::kTooShort);
  const SdoAbort a = commit_write(index_, sub_, buffer_);
  if (a != SdoAbort::kNone) return abort(index_, sub_, a);
  state_ = State::kIdle;
  return ok;
}

SdoServer::Payload SdoServer::initiate_upload(std::span<const std::uint8_t> d, hal::Nanos now) {
  const std::uint16_t index = mux_index(d);
  const std::uint8_t sub = d[3];
  state_ = State::kIdle;
  const SdoAbort a = od_.check_read(index, sub);
  if (a != SdoAbort::kNone) return abort(index, sub, a);
  const int row = od_.row(index, sub);
  const Entry& e = od_.entry(row);
  const std::size_t size = value_size(e);
  if (size <= 4 && size > 0) {
    Payload p = reply(static_cast<std::uint8_t>(0x43 | ((4 - size) << 2)), index, sub);
    encode_value(e, od_.get_row(row), std::span<std::uint8_t>(p).subspan(4, size));
    return p;
  }
  buffer_.assign(size, 0);
  encode_value(e, od_.get_row(row), buffer_);
  Payload p = reply(sdo::kUploadSegmentedInitiate, index, sub);
  for (int i = 0; i < 4; ++i) p[4 + i] = static_cast<std::uint8_t>(size >> (8 * i));
  state_ = State::kUpload;
  index_ = index;
  sub_ = sub;
  toggle_ = false;
  offset_ = 0;
  last_activity_ = now;
  return p;
}

SdoServer::Payload SdoServer::upload_segment(std::span<const std::uint8_t> d, hal::Nanos now) {
  if (state_ != State::kUpload) return abort(index_, sub_, SdoAbort::kBadCommand);
  const bool t = d[0] & sdo::kToggleBit;
  if (t != toggle_) return abort(index_, sub_, SdoAbort::kToggleNotAlternated);
  const std::size_t n = std::min<std::size_t>(sdo::kSegmentPayload, buffer_.size() - offset_);
  const bool last = offset_ + n == buffer_.size();
  Payload p{};
  p[0] = static_cast<std::uint8_t>(sdo::kUploadSegmentResponse | (t ? sdo::kToggleBit : 0) |
                                   ((7 - n) << 1) | (last ? sdo::kLastSegmentBit : 0));
  std::copy_n(buffer_.begin() + static_cast<std::ptrdiff_t>(offset_), n, p.begin() + 1);
  offset_ += n;
  toggle_ = !toggle_;
  last_activity_ = now;
  if (last) state_ = State::kIdle;
  return p;
}

}  // namespace hip::sim::epos
