// sim/runner/plot.cpp: see plot.hpp. posix_spawn, not system(): no shell, arguments passed as is.
#include "sim/runner/plot.hpp"

#include <fmt/format.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

extern char** environ;

namespace hip::sim::runner {

void run_plot_tool(const std::vector<std::string>& args) {
  std::vector<std::string> argv_s = {HIP_PYTHON,
                                     std::string(HIP_SOURCE_DIR) + "/host_tools/plot/plot_csv.py"};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& s : argv_s) argv.push_back(s.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ);
  if (rc != 0)
    throw std::runtime_error(fmt::format("cannot run {}: {}", argv_s[0], std::strerror(rc)));
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw std::runtime_error(fmt::format("plotting failed ({} {})", argv_s[0], argv_s[1]));
}

void plot_telemetry(const std::string& csv, const std::string& png, const std::string& title) {
  run_plot_tool({csv,        png,
                 "--x",      "t",
                 "--xlabel", "t (s)",
                 "--title",  title,
                 "--panel",  "link angle (rad)=theta1,theta2,theta3",
                 "--panel",  "motor torque (N mm)=taum1,taum2,taum3",
                 "--panel",  "orientation (rad)=qd1,qd2,qd3,q1,q2,q3",
                 "--panel",  "tracking error (deg)=err_deg",
                 "--scale",  "taum1=1000",
                 "--scale",  "taum2=1000",
                 "--scale",  "taum3=1000"});
}

}  // namespace hip::sim::runner
