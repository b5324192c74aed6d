// tests/host_tools/run_command.hpp: runs a command line the way a person at a shell would and
// captures its exit code, stdout and stderr, so the CLI tests assert on what users see.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

namespace hip::test {

struct CommandResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

inline std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

inline CommandResult run_command(const std::string& cmdline) {
  static int counter = 0;
  const std::string err_path = ::testing::TempDir() + "/cmd_stderr_" + std::to_string(::getpid()) +
                               "_" + std::to_string(counter++);
  const std::string full = cmdline + " 2>" + err_path;
  CommandResult r;
  FILE* p = ::popen(full.c_str(), "r");
  if (p == nullptr) return r;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int status = ::pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = slurp(err_path);
  std::remove(err_path.c_str());
  return r;
}

}  // namespace hip::test
