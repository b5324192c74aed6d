// firmware/canopen/sdo_client.cpp: see sdo_client.hpp. Command specifiers per CiA 301 7.2.4.3:
// the server's answer class is byte 0 >> 5 (scs): 3 download initiate, 1 download segment,
// 2 upload initiate, 0 upload segment, 4 abort.
#include "firmware/canopen/sdo_client.hpp"

namespace hip::canopen {
namespace {

constexpr std::uint8_t kScsUploadSegment = 0;
constexpr std::uint8_t kScsDownloadSegment = 1;
constexpr std::uint8_t kScsUploadInitiate = 2;
constexpr std::uint8_t kScsDownloadInitiate = 3;
constexpr std::uint8_t kScsAbort = 4;

std::uint32_t le32(const std::uint8_t* d) noexcept {
  return std::uint32_t{d[0]} | std::uint32_t{d[1]} << 8 | std::uint32_t{d[2]} << 16 |
         std::uint32_t{d[3]} << 24;
}

std::array<std::uint8_t, 8> header(std::uint8_t cmd, ObjectAddress a) noexcept {
  return {cmd,
          static_cast<std::uint8_t>(a.index & 0xFF),
          static_cast<std::uint8_t>(a.index >> 8),
          a.sub,
          0,
          0,
          0,
          0};
}

}  // namespace

bool SdoClient::send(const std::array<std::uint8_t, 8>& d) noexcept {
  if (bus_ == nullptr) return false;
  hal::CanFrame f{};
  f.id = cob::kSdoRx + node_;
  f.len = 8;
  f.data = d;
  return bus_->send(f) == hal::SendStatus::kOk;
}

void SdoClient::fail(SdoError e, SdoAbort code, bool send_abort) noexcept {
  result_.error = e;
  result_.abort = code;
  state_ = SdoState::kFailed;
  if (send_abort) {
    auto d = header(sdo::kAbort, obj_);
    const auto c = static_cast<std::uint32_t>(code);
    for (int i = 0; i < 4; ++i) d[4 + i] = static_cast<std::uint8_t>(c >> (8 * i));
    (void)send(d);
  }
}

void SdoClient::begin(ObjectAddress obj, std::uint8_t initiate_scs) noexcept {
  if (state_ != SdoState::kIdle) {
    prev_scs_ = initiate_scs_;
    prev_obj_ = obj_;
  }
  obj_ = obj;
  initiate_scs_ = initiate_scs;
  result_ = {SdoError::kNone, SdoAbort::kNone, obj};
}

bool SdoClient::download(ObjectAddress obj, std::span<const std::uint8_t> data,
                         hal::Nanos now) noexcept {
  if (busy()) {
    result_ = {SdoError::kBusy, SdoAbort::kNone, obj};
    return false;
  }
  begin(obj, kScsDownloadInitiate);
  size_ = 0;
  if (data.size() > kMaxData || data.empty()) {
    fail(SdoError::kTooLarge, SdoAbort::kTypeLength, false);
    return false;
  }
  for (std::size_t i = 0; i < data.size(); ++i) buf_[i] = data[i];
  size_ = data.size();
  offset_ = 0;
  toggle_ = false;
  std::array<std::uint8_t, 8> d{};
  if (size_ <= 4) {
    d = header(static_cast<std::uint8_t>(sdo::kDownloadInitiate | 0x03 | ((4 - size_) << 2)), obj);
    for (std::size_t i = 0; i < size_; ++i) d[4 + i] = buf_[i];
  } else {
    d = header(sdo::kDownloadSegmentedInitiate, obj);
    for (int i = 0; i < 4; ++i) d[4 + i] = static_cast<std::uint8_t>(size_ >> (8 * i));
  }
  state_ = SdoState::kDownloadInitiate;
  deadline_ = now + timeout_;
  if (!send(d)) {
    fail(SdoError::kSendFailed, SdoAbort::kNone, false);
    return false;
  }
  return true;
}

bool SdoClient::download_u32(ObjectAddress obj, std::uint32_t value, std::uint8_t size,
                             hal::Nanos now) noexcept {
  std::array<std::uint8_t, 4> b{};
  for (int i = 0; i < 4; ++i) b[i] = static_cast<std::uint8_t>(value >> (8 * i));
  return download(obj, std::span<const std::uint8_t>(b.data(), size > 4 ? 4 : size), now);
}

bool SdoClient::upload(ObjectAddress obj, hal::Nanos now) noexcept {
  if (busy()) {
    result_ = {SdoError::kBusy, SdoAbort::kNone, obj};
    return false;
  }
  begin(obj, kScsUploadInitiate);
  size_ = 0;
  expected_ = 0;
  toggle_ = false;
  state_ = SdoState::kUploadInitiate;
  deadline_ = now + timeout_;
  if (!send(header(sdo::kUploadInitiate, obj))) {
    fail(SdoError::kSendFailed, SdoAbort::kNone, false);
    return false;
  }
  return true;
}

bool SdoClient::send_segment() noexcept {
  const std::size_t n = size_ - offset_ > 7 ? 7 : size_ - offset_;
  const bool last = offset_ + n == size_;
  std::array<std::uint8_t, 8> d{};
  d[0] = static_cast<std::uint8_t>(sdo::kDownloadSegment | (toggle_ ? sdo::kToggleBit : 0) |
                                   ((7 - n) << 1) | (last ? sdo::kLastSegmentBit : 0));
  for (std::size_t i = 0; i < n; ++i) d[1 + i] = buf_[offset_ + i];
  offset_ += n;
  return send(d);
}

bool SdoClient::process(const hal::CanFrame& f, hal::Nanos now) noexcept {
  if (f.extended || f.rtr || f.id != cob::kSdoTx + node_) return false;
  if (!busy()) return true;  // a stray answer: ours by COB-ID, nothing to do with it
  if (f.len != 8) {
    fail(SdoError::kProtocol, SdoAbort::kBadCommand, true);
    return true;
  }
  const std::uint8_t cmd = f.data[0];
  const std::uint8_t scs = cmd >> 5;
  const auto* d = f.data.data();
  const ObjectAddress mux{static_cast<std::uint16_t>(d[1] | (d[2] << 8)), d[3]};
  if (scs == kScsAbort) {
    fail(SdoError::kServerAbort, static_cast<SdoAbort>(le32(d + 4)), false);
    return true;
  }
  deadline_ = now + timeout_;
  switch (state_) {
    case SdoState::kDownloadInitiate:
      if (scs != kScsDownloadInitiate || mux != obj_) break;
      if (size_ <= 4) {
        finish();
      } else if (!send_segment()) {
        fail(SdoError::kSendFailed, SdoAbort::kNone, false);
      } else {
        state_ = SdoState::kDownloadSegment;
      }
      return true;
    case SdoState::kDownloadSegment: {
      if (scs != kScsDownloadSegment) break;
      if (((cmd & sdo::kToggleBit) != 0) != toggle_) {
        fail(SdoError::kProtocol, SdoAbort::kToggleNotAlternated, true);
        return true;
      }
      toggle_ = !toggle_;
      if (offset_ == size_) {
        finish();
      } else if (!send_segment()) {
        fail(SdoError::kSendFailed, SdoAbort::kNone, false);
      }
      return true;
    }
    case SdoState::kUploadInitiate: {
      if (scs != kScsUploadInitiate || mux != obj_) break;
      const bool expedited = (cmd & 0x02) != 0;
      const bool sized = (cmd & 0x01) != 0;
      if (expedited) {
        const std::size_t n = sized ? 4 - ((cmd >> 2) & 0x03) : 4;
        for (std::size_t i = 0; i < n; ++i) buf_[i] = d[4 + i];
        size_ = n;
        finish();
        return true;
      }
      expected_ = sized ? le32(d + 4) : 0;
      if (expected_ > kMaxData) {
        fail(SdoError::kTooLarge, SdoAbort::kOutOfMemory, true);
        return true;
      }
      state_ = SdoState::kUploadSegment;
      if (!send(header(static_cast<std::uint8_t>(sdo::kUploadSegment), ObjectAddress{0, 0}))) {
        fail(SdoError::kSendFailed, SdoAbort::kNone, false);
      }
      return true;
    }
    case SdoState::kUploadSegment: {
      if (scs != kScsUploadSegment) break;
      if (((cmd & sdo::kToggleBit) != 0) != toggle_) {
        fail(SdoError::kProtocol, SdoAbort::kToggleNotAlternated, true);
        return true;
      }
      const std::size_t n = 7 - ((cmd >> 1) & 0x07);
      if (size_ + n > kMaxData || (expected_ != 0 && size_ + n > expected_)) {
        fail(SdoError::kTooLarge, SdoAbort::kOutOfMemory, true);
        return true;
      }
      for (std::size_t i = 0; i < n; ++i) buf_[size_ + i] = d[1 + i];
      size_ += n;
      toggle_ = !toggle_;
      if ((cmd & sdo::kLastSegmentBit) != 0) {
        if (expected_ != 0 && size_ != expected_) {
          fail(SdoError::kProtocol, SdoAbort::kTypeLength, true);
        } else {
          finish();
        }
        return true;
      }
      std::array<std::uint8_t, 8> req{};
      req[0] = static_cast<std::uint8_t>(sdo::kUploadSegment | (toggle_ ? sdo::kToggleBit : 0));
      if (!send(req)) fail(SdoError::kSendFailed, SdoAbort::kNone, false);
      return true;
    }
    default:
      return true;
  }
  if (scs == prev_scs_ && mux == prev_obj_) return true;  // the previous transfer's, late
  fail(SdoError::kProtocol, SdoAbort::kBadCommand, true);
  return true;
}

void SdoClient::poll(hal::Nanos now) noexcept {
  if (busy() && now >= deadline_) fail(SdoError::kTimeout, SdoAbort::kTimeout, true);
}

std::uint32_t SdoClient::data_u32() const noexcept {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < size_ && i < 4; ++i) v |= std::uint32_t{buf_[i]} << (8 * i);
  return v;
}

}  // namespace hip::canopen
