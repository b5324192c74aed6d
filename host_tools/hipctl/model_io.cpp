// host_tools/hipctl/model_io.cpp: see model_io.hpp.
#include "host_tools/hipctl/model_io.hpp"

#include <fmt/core.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include "firmware/model/default_parameters.hpp"
#include "firmware/model/params_toml.hpp"
#include "host_tools/hipctl/cli_error.hpp"

namespace hip::tools {

namespace {
template <typename F>
model::Vec3<double> peak(const std::vector<TrajectoryRow>& rows, F field) {
  model::Vec3<double> m = model::Vec3<double>::Zero();
  for (const auto& r : rows) m = m.cwiseMax(field(r).cwiseAbs());
  return m;
}
}  // namespace

model::Vec3<double> TrajectoryTable::peak_abs_tau() const {
  return peak(rows, [](const TrajectoryRow& r) { return r.tau; });
}
model::Vec3<double> TrajectoryTable::peak_abs_tau_motor() const {
  return peak(rows, [](const TrajectoryRow& r) { return r.tau_motor; });
}
model::Vec3<double> TrajectoryTable::peak_abs_dtheta() const {
  return peak(rows, [](const TrajectoryRow& r) { return r.dtheta; });
}

model::Parameters<double> load_parameters_or_default(const std::string& path) {
  if (path.empty()) return model::default_parameters<double>();
  try {
    return model::load_parameters(path);
  } catch (const std::runtime_error& e) {
    throw BadInput(e.what());
  }
}

void write_trajectory_csv(const TrajectoryTable& table, const std::string& path) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw BadInput(fmt::format("cannot write {}: {}", path, std::strerror(errno)));
    out << "t,alpha,beta,gamma,theta1,theta2,theta3,dtheta1,dtheta2,dtheta3,"
           "ddtheta1,ddtheta2,ddtheta3,tau1,tau2,tau3,tau_motor1,tau_motor2,tau_motor3\n";
    auto put = [&out](const model::Vec3<double>& v) {
      out << fmt::format(",{:.12g},{:.12g},{:.12g}", v(0), v(1), v(2));
    };
    for (const auto& r : table.rows) {
      out << fmt::format("{:.6f}", r.t);
      put(r.q);
      put(r.theta);
      put(r.dtheta);
      put(r.ddtheta);
      put(r.tau);
      put(r.tau_motor);
      out << '\n';
    }
    if (!out) {
      std::remove(tmp.c_str());
      throw Failure(fmt::format("writing {} failed", path));
    }
  }
  // Written whole or not at all: a half-written CSV never replaces a good one.
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    std::remove(tmp.c_str());
    throw Failure(fmt::format("cannot move {} into place: {}", path, std::strerror(err)));
  }
}

void run_plot(const std::vector<std::string>& args) {
  std::vector<std::string> argv_s = {HIP_PYTHON,
                                     std::string(HIP_SOURCE_DIR) + "/host_tools/plot/plot_csv.py"};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& s : argv_s) argv.push_back(s.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw Failure(fmt::format("cannot start the plotter: {}", std::strerror(errno)));
  if (pid == 0) {
    execv(argv[0], argv.data());
    std::fprintf(stderr, "hipctl: error: cannot run %s: %s\n", argv[0], std::strerror(errno));
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw Failure(fmt::format("plotting failed ({} {})", argv_s[0], argv_s[1]));
  }
}

void plot_trajectory(const std::string& csv, const std::string& png) {
  run_plot({csv, png, "--x", "t", "--xlabel", "t (s)", "--title",
            "Paper trajectory (eq. 36): motor speeds and driving torques", "--panel",
            "motor speed (rad/s)=dtheta1,dtheta2,dtheta3", "--panel",
            "link torque (N mm)=tau1,tau2,tau3", "--scale", "tau1=1000", "--scale", "tau2=1000",
            "--scale", "tau3=1000"});
}

}  // namespace hip::tools
