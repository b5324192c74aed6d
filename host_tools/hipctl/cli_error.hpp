// host_tools/hipctl/cli_error.hpp: how hipctl reports bad input. Subcommands throw one of these at
// the edge; main prints one line naming the problem and exits with the documented code.
// Exit codes: 0 ok, 1 runtime failure (timeout, bus error, command refused), 2 bad input
// (usage, a non-number, a missing file, a pose out of reach).
#pragma once

#include <stdexcept>
#include <string>

namespace hip::tools {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitBadInput = 2;

struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Failure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace hip::tools
