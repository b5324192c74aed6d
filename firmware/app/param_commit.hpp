// firmware/app/param_commit.hpp: one parameter-store entry written a few words per main-loop
// pass (param_store.hpp gives the layout and the order), so that writing the record never stalls
// a control cycle: no erase (the spare slot was erased at boot, ParamStore::prepare), and each
// step() programs at most `words` 32-bit words, then reads back at most kVerifyBytesPerPass bytes.
//
// Why a few words: while the STM32F405 programs a word every flash fetch waits (the cycle runs
// from flash), for 16 us typical and 100 us at most per word (DS8626 table 43, x32 parallelism).
// kWordsPerPass = 2 bounds a pass's stall at 200 us of the 1 ms period; a record of kRecordBytes
// (1272) takes 2 + 318 + 1 words in 161 passes, then 21 passes of read-back: about 0.18 s.
//
// Steps: kHeader (sequence, length) -> kRecord (its words, the last one padded with 0xFF) ->
// kCommit (the commit word: from here on the entry is the newest) -> kVerify (record and header
// read back and compared) -> done. A power cut before kCommit's word leaves an entry that is not
// committed, so the previous one stays in force; after it, the new entry is complete.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "firmware/app/param_storage.hpp"
#include "firmware/app/param_store.hpp"

namespace hip::app {

class ParamCommit {
 public:
  static constexpr int kWordsPerPass = 2;
  static constexpr std::size_t kVerifyBytesPerPass = 64;

  // `record` must stay unchanged until !busy() (the service's receive buffer; empty: the erase
  // marker). A refused place (place.status) ends the commit at once with that status.
  void start(ParamStorage& storage, const EntryPlace& place,
             std::span<const std::uint8_t> record) noexcept;
  // At most `words` word programs and kVerifyBytesPerPass bytes of read-back.
  void step(int words) noexcept;
  bool busy() const noexcept { return stage_ != Stage::kDone; }
  StoreStatus status() const noexcept { return status_; }  // once !busy()
  std::size_t record_bytes() const noexcept { return record_.size(); }

 private:
  enum class Stage : std::uint8_t { kHeader, kRecord, kCommit, kVerify, kDone };
  bool program_word(std::size_t offset, std::uint32_t w) noexcept;
  std::uint32_t record_word(std::size_t i) const noexcept;  // bytes i..i+3, 0xFF past the end
  void verify_step() noexcept;
  void end(StoreStatus s) noexcept {
    status_ = s;
    stage_ = Stage::kDone;
  }

  ParamStorage* storage_ = nullptr;
  EntryPlace place_{};
  std::span<const std::uint8_t> record_{};
  std::size_t pos_ = 0;  // the stage's next byte
  Stage stage_ = Stage::kDone;
  StoreStatus status_ = StoreStatus::kOk;
};

}  // namespace hip::app
