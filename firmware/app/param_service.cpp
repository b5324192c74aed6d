// firmware/app/param_service.cpp: see param_service.hpp for the boot rule and the transfer.
#include "firmware/app/param_service.hpp"

#include "firmware/app/host_server.hpp"

namespace hip::app {
namespace {

// Appends to a NUL-terminated line in a fixed buffer (no snprintf: it may allocate on newlib).
class Line {
 public:
  explicit Line(std::span<char> out) noexcept : out_(out) {}
  Line& operator<<(std::string_view s) noexcept {
    for (char c : s) {
      if (n_ + 1 < out_.size()) out_[n_++] = c;
    }
    if (!out_.empty()) out_[n_] = '\0';
    return *this;
  }
  Line& operator<<(std::uint32_t v) noexcept {
    std::array<char, 10> d{};
    std::size_t k = 0;
    do {
      d[k++] = static_cast<char>('0' + v % 10);
      v /= 10;
    } while (v != 0 && k < d.size());
    while (k > 0) *this << std::string_view(&d[--k], 1);
    return *this;
  }
  std::string_view view() const noexcept { return std::string_view(out_.data(), n_); }

 private:
  std::span<char> out_;
  std::size_t n_ = 0;
};

std::uint32_t detail(ParamResult r, control::FaultCode fault, std::size_t bytes,
                     std::uint8_t status = 0) noexcept {
  return pack_param_detail(ParamReplyDetail{r, status, static_cast<std::uint8_t>(fault),
                                            static_cast<std::uint16_t>(bytes)});
}

}  // namespace

BootParameters boot_parameters(ParamStorage* storage,
                               const model::Parameters<double>& defaults) noexcept {
  BootParameters b;
  b.params = defaults;
  b.has_storage = storage != nullptr;
  if (storage == nullptr) return b;
  model::RecordBytes raw{};
  ParamStore store(*storage);
  // The only erase: here, before the cycle starts (param_store.hpp). A failure shows at the first
  // commit (no erased space), not now: the stored record is still read.
  (void)store.prepare();
  model::Parameters<double> p{};
  b.load = store.load_newest(p, raw);
  if (b.load.kind == LoadKind::kOk) b.params = p;
  b.motion_locked = b.load.kind == LoadKind::kRefused;
  return b;
}

std::string_view boot_line(const BootParameters& b, std::span<char> out) noexcept {
  Line l(out);
  l << "params: ";
  if (!b.has_storage) return (l << "no parameter storage, compiled-in defaults").view();
  switch (b.load.kind) {
    case LoadKind::kEmpty:
      return (l << "no record stored, compiled-in defaults").view();
    case LoadKind::kOk:
      return (l << "record " << b.load.sequence << " (slot "
                << static_cast<std::uint32_t>(b.load.slot) << ") in use")
          .view();
    case LoadKind::kRefused:
      break;
  }
  l << "record " << b.load.sequence << " (slot " << static_cast<std::uint32_t>(b.load.slot)
    << ") refused: ";
  if (b.load.storage_error) {
    l << "storage read failed";
  } else {
    l << model::record_status_name(b.load.record.status);
    if (b.load.record.status == model::RecordStatus::kVersion)
      l << " " << std::uint32_t{b.load.record.version};
    if (b.load.record.status == model::RecordStatus::kValue)
      l << " (" << b.load.record.check.key_view() << ": "
        << model::problem_text(b.load.record.check.problem) << ")";
  }
  return (l << "; motion locked, compiled-in defaults until a valid record is stored and the node "
               "restarts")
      .view();
}

void ParamService::decode(const hal::CanFrame& f, bool still, control::FaultCode fault,
                          HostServer& host) noexcept {
  if (f.extended || f.rtr) return;
  if (f.id == host::id::kParamData) return data(f);
  control(f, still, fault, host);
}

void ParamService::data(const hal::CanFrame& f) noexcept {
  if (!open_ || broken_) return;
  const std::size_t offset = std::size_t{f.data[0]} | std::size_t{f.data[1]} << 8;
  const std::size_t n = expected_ - received_ < host::kParamChunkBytes ? expected_ - received_
                                                                       : host::kParamChunkBytes;
  if (f.len != 8 || offset != received_ || n == 0) {
    broken_ = true;
    broken_at_ = received_;
    return;
  }
  for (std::size_t i = 0; i < n; ++i) rx_[received_ + i] = f.data[2 + i];
  received_ += n;
}

void ParamService::control(const hal::CanFrame& f, bool still, control::FaultCode fault,
                           HostServer& host) noexcept {
  using host::RefusalReason;
  const std::uint8_t seq = f.len > 1 ? f.data[1] : 0;
  auto answer = [&](RefusalReason why, ParamResult r, std::size_t bytes, std::uint8_t extra = 0) {
    if (why != RefusalReason::kAccepted) ++host.counters().refused;
    host.reply(host::id::kParamControl, seq, why, detail(r, fault, bytes, extra));
  };
  if (f.len != host::find_message(host::id::kParamControl)->length)
    return answer(RefusalReason::kMalformed, ParamResult::kOk, 0);
  const auto op = static_cast<host::ParamOp>(f.data[0]);
  const std::size_t arg = std::size_t{f.data[2]} | std::size_t{f.data[3]} << 8;
  if (op != host::ParamOp::kUploadBegin && op != host::ParamOp::kUploadCommit &&
      op != host::ParamOp::kRead && op != host::ParamOp::kErase)
    return answer(RefusalReason::kUnknownCommand, ParamResult::kOk, 0);
  if (storage_ == nullptr) return answer(RefusalReason::kWrongMode, ParamResult::kNoStorage, 0);
  if (answer_pending_) return answer(RefusalReason::kBusy, ParamResult::kOk, 0);
  ParamStore store(*storage_);
  switch (op) {
    case host::ParamOp::kUploadBegin:
      open_ = false;
      if (!still) return answer(RefusalReason::kWrongMode, ParamResult::kMayMove, 0);
      if (arg < model::kRecordHeaderBytes || arg > rx_.size())
        return answer(RefusalReason::kOutOfRange, ParamResult::kRecordRefused, arg,
                      static_cast<std::uint8_t>(model::RecordStatus::kLength));
      open_ = true;
      expected_ = arg;
      received_ = 0;
      broken_ = false;
      return answer(RefusalReason::kAccepted, ParamResult::kOk, arg);
    case host::ParamOp::kUploadCommit: {
      if (!open_) return answer(RefusalReason::kWrongMode, ParamResult::kNotOpen, 0);
      open_ = false;
      if (!still) return answer(RefusalReason::kWrongMode, ParamResult::kMayMove, 0);
      if (broken_ || received_ != expected_ || arg != expected_)
        return answer(RefusalReason::kMalformed, ParamResult::kTransfer,
                      broken_ ? broken_at_ : received_);
      model::Parameters<double> p{};
      const model::RecordResult r =
          model::decode_record(std::span<const std::uint8_t>(rx_).first(received_), p);
      if (!r.ok())
        return answer(RefusalReason::kOutOfRange, ParamResult::kRecordRefused, received_,
                      static_cast<std::uint8_t>(r.status));
      commit_.start(*storage_, store.place(received_),
                    std::span<const std::uint8_t>(rx_).first(received_));
      commit_seq_ = seq;
      answer_pending_ = true;  // step() writes it and answers when it ends
      return;
    }
    case host::ParamOp::kRead: {
      const LoadResult r = store.read_newest(tx_);
      if (r.kind == LoadKind::kEmpty)
        return answer(RefusalReason::kWrongMode, ParamResult::kNoRecord, 0);
      if (r.storage_error) return answer(RefusalReason::kBusy, ParamResult::kStoreFailed, 0);
      tx_len_ = r.length;
      tx_off_ = 0;
      return answer(RefusalReason::kAccepted, ParamResult::kOk, r.length);
    }
    case host::ParamOp::kErase: {
      if (!still) return answer(RefusalReason::kWrongMode, ParamResult::kMayMove, 0);
      commit_.start(*storage_, store.place(0), {});  // the erase marker
      commit_seq_ = seq;
      answer_pending_ = true;
      return;
    }
  }
}

void ParamService::step(control::FaultCode fault, HostServer& host) noexcept {
  if (!answer_pending_) return;
  commit_.step(ParamCommit::kWordsPerPass);  // nothing when it was refused at start
  if (commit_.busy()) return;
  answer_pending_ = false;
  const StoreStatus s = commit_.status();
  const std::size_t bytes = commit_.record_bytes();
  if (s != StoreStatus::kOk) {
    ++host.counters().refused;
    return host.reply(
        host::id::kParamControl, commit_seq_, host::RefusalReason::kBusy,
        detail(ParamResult::kStoreFailed, fault, bytes, static_cast<std::uint8_t>(s)));
  }
  if (bytes > 0) ++stores_;
  host.reply(host::id::kParamControl, commit_seq_, host::RefusalReason::kAccepted,
             detail(ParamResult::kOk, fault, bytes));
}

bool ParamService::next_frame(hal::CanFrame& out) noexcept {
  if (tx_off_ >= tx_len_) return false;
  out = param_data_frame(std::span<const std::uint8_t>(tx_).first(tx_len_), tx_off_,
                         host::id::kParamReadData);
  tx_off_ += host::kParamChunkBytes;
  return true;
}

}  // namespace hip::app
