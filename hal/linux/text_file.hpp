// hal/linux/text_file.hpp: reads a whole input file (parameters, trajectories, drive
// configurations) that a person named on a command line, refusing what is not a text file
// before reading it: a directory (which std::ifstream opens and reads as empty, so defaults were
// taken silently), a device or FIFO such as /dev/zero (which never ends), a file over a stated
// size, and bytes no text file has (NUL). A value, not an exception, like open_bus(): the
// firmware's Linux port reads its --config with it too.
#pragma once

#include <cstddef>
#include <string>

namespace hip::hal {

inline constexpr std::size_t kMaxTextFileBytes = 16u << 20;  // far above any table or config here

struct TextFileResult {
  std::string text;   // the whole file
  std::string error;  // one line naming the file and the problem; empty on success

  explicit operator bool() const noexcept { return error.empty(); }
};

// `what` names the file's role in the message ("parameter file", "trajectory file").
TextFileResult read_text_file(const std::string& path, const std::string& what,
                              std::size_t max_bytes = kMaxTextFileBytes);

// The error for an output path that cannot be written before anything is computed (a directory,
// a missing parent folder), empty when it can; creates nothing.
std::string check_output_path(const std::string& path, const std::string& what);

}  // namespace hip::hal
