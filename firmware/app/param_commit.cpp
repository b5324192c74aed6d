// firmware/app/param_commit.cpp: see param_commit.hpp (the order) and param_store.hpp (the layout).
#include "firmware/app/param_commit.hpp"

#include <array>

#include "firmware/model/param_record.hpp"

namespace hip::app {

void ParamCommit::start(ParamStorage& storage, const EntryPlace& place,
                        std::span<const std::uint8_t> record) noexcept {
  storage_ = &storage;
  place_ = place;
  record_ = record;
  pos_ = 0;
  stage_ = Stage::kHeader;
  status_ = StoreStatus::kOk;
  if (place.status != StoreStatus::kOk) end(place.status);
}

bool ParamCommit::program_word(std::size_t offset, std::uint32_t w) noexcept {
  std::array<std::uint8_t, 4> b{};
  model::detail::put_le(b.data(), w, 4);
  return storage_->program(place_.slot, place_.offset + offset, b);
}

std::uint32_t ParamCommit::record_word(std::size_t i) const noexcept {
  std::uint32_t w = 0;
  for (std::size_t k = 0; k < 4; ++k) {
    const std::uint32_t b = i + k < record_.size() ? record_[i + k] : 0xFFu;
    w |= b << (8 * k);
  }
  return w;
}

void ParamCommit::step(int words) noexcept {
  const auto length = static_cast<std::uint32_t>(record_.size());
  for (; words > 0 && busy() && stage_ != Stage::kVerify; --words) {
    switch (stage_) {
      case Stage::kHeader:  // sequence at +0, length at +4
        if (!program_word(pos_, pos_ == 0 ? place_.sequence : length))
          return end(StoreStatus::kProgramFailed);
        pos_ += 4;
        if (pos_ == 8) {
          stage_ = record_.empty() ? Stage::kCommit : Stage::kRecord;
          pos_ = 0;
        }
        break;
      case Stage::kRecord:
        if (!program_word(kSlotHeaderBytes + pos_, record_word(pos_)))
          return end(StoreStatus::kProgramFailed);
        pos_ += 4;
        if (pos_ >= record_.size()) stage_ = Stage::kCommit;
        break;
      case Stage::kCommit:  // flushed on both sides: param_storage.hpp says why
        if (!storage_->flush() || !program_word(8, entry_commit_word(place_.sequence, length)) ||
            !storage_->flush())
          return end(StoreStatus::kProgramFailed);
        stage_ = Stage::kVerify;
        pos_ = 0;
        break;
      case Stage::kVerify:
      case Stage::kDone:
        break;
    }
  }
  if (stage_ == Stage::kVerify && words > 0) verify_step();
}

void ParamCommit::verify_step() noexcept {
  if (pos_ < record_.size()) {
    std::array<std::uint8_t, kVerifyBytesPerPass> chunk{};
    const std::size_t n =
        record_.size() - pos_ < chunk.size() ? record_.size() - pos_ : chunk.size();
    const std::span<std::uint8_t> part = std::span<std::uint8_t>(chunk).first(n);
    if (!storage_->read(place_.slot, place_.offset + kSlotHeaderBytes + pos_, part))
      return end(StoreStatus::kVerifyFailed);
    for (std::size_t i = 0; i < n; ++i) {
      if (part[i] != record_[pos_ + i]) return end(StoreStatus::kVerifyFailed);
    }
    pos_ += n;
    return;
  }
  std::array<std::uint8_t, 12> h{};
  if (!storage_->read(place_.slot, place_.offset, h)) return end(StoreStatus::kVerifyFailed);
  const auto word = [&h](std::size_t at) {
    return static_cast<std::uint32_t>(model::detail::get_le(h.data() + at, 4));
  };
  const auto length = static_cast<std::uint32_t>(record_.size());
  if (word(0) != place_.sequence || word(4) != length ||
      word(8) != entry_commit_word(place_.sequence, length))
    return end(StoreStatus::kVerifyFailed);
  end(StoreStatus::kOk);
}

}  // namespace hip::app
