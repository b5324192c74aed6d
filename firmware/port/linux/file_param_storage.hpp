// firmware/port/linux/file_param_storage.hpp: hip-firmware's parameter storage
// (`--param-store FILE`): the two slots of app::ParamStorage as the two halves of one file of
// 2 x kFileSlotBytes bytes, with flash semantics (an erased slot is 0xFF; programming ANDs bytes
// in, as flash clears bits). A program is a pwrite into the page cache; flush() is the fsync,
// which a commit calls before and after its commit word (param_commit.hpp), so a record the node
// reports stored is on the disk and a power cut leaves at worst an uncommitted entry that the store
// ignores (param_store.hpp). Two fsyncs a commit, not one per word: each is a main-loop pass that
// blocks on the disk. An erase (boot only) is fsynced at once. A missing file is created erased; a
// file of another size is refused.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "firmware/app/param_storage.hpp"

namespace hip::port {

// Room for a dozen entries a slot (param_store.hpp): commits append, the boot erases the spare.
inline constexpr std::size_t kFileSlotBytes = 16384;

class FileParamStorage final : public app::ParamStorage {
 public:
  // Opens or creates `path`; on failure error() says why in one line and every call fails.
  explicit FileParamStorage(const std::string& path);
  ~FileParamStorage() override;
  FileParamStorage(const FileParamStorage&) = delete;
  FileParamStorage& operator=(const FileParamStorage&) = delete;

  const std::string& error() const noexcept { return error_; }
  std::size_t slot_size() const noexcept override { return kFileSlotBytes; }
  bool read(std::size_t slot, std::size_t offset, std::span<std::uint8_t> out) noexcept override;
  bool erase(std::size_t slot) noexcept override;
  bool program(std::size_t slot, std::size_t offset,
               std::span<const std::uint8_t> data) noexcept override;
  bool flush() noexcept override;

 private:
  bool in_slot(std::size_t slot, std::size_t offset, std::size_t n) const noexcept {
    return fd_ >= 0 && slot < kSlots && offset <= kFileSlotBytes && n <= kFileSlotBytes - offset;
  }
  int fd_ = -1;
  std::string error_;
};

}  // namespace hip::port
