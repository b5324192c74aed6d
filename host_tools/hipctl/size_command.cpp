// host_tools/hipctl/size_command.cpp: `hipctl size`, motor sizing for a trajectory and payload
// (host_tools/hipctl/motor_sizing.hpp has the checks): a table per transmission candidate,
// verdict per motor, and the smallest gear ratio that passes.
#include <fmt/core.h>

#include <string>
#include <vector>

#include "firmware/control/trajectory_paper.hpp"
#include "firmware/port/linux/cli_checks.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/commands.hpp"
#include "host_tools/hipctl/model_io.hpp"
#include "host_tools/hipctl/motor_sizing.hpp"
#include "host_tools/hipctl/parse.hpp"
#include "host_tools/hipctl/trajectory_file.hpp"

namespace hip::tools {

std::vector<QSample> sample_trajectory(const std::string& which, double dt) {
  std::vector<QSample> out;
  if (which == "paper") {
    const int n = static_cast<int>(std::lround(control::kPaperTrajectoryDuration<double> / dt));
    for (int k = 0; k <= n; ++k) {
      const auto s = control::paper_trajectory<double>(k * dt);
      out.push_back({k * dt, s.q, s.qdot, s.qddot});
    }
    return out;
  }
  const QTrajectoryFile f = read_trajectory_file(which);
  for (double t = f.t_begin(); t <= f.t_end() + 1e-12; t += dt) {
    const auto s = f.sample(t);
    out.push_back({t, s.q, s.qdot, s.qddot});
  }
  return out;
}

namespace {

void print_case(const SizingCase& c, double nominal) {
  fmt::print("{} (efficiency {:.0f} %){}\n", c.name, c.efficiency * 100.0,
             c.pass() ? "  -> PASS" : "");
  for (int i = 0; i < 3; ++i) {
    const MotorLoad& m = c.motors[static_cast<std::size_t>(i)];
    fmt::print(
        "  motor {}: peak {:7.1f} mN*m  RMS {:7.1f} mN*m ({:4.0f} % of nominal)  "
        "speed {:6.0f} rpm  voltage {:5.1f} V  {}\n",
        i + 1, m.peak_torque * 1e3, m.rms_torque * 1e3, 100.0 * m.rms_torque / nominal,
        m.peak_speed * 60.0 / (2.0 * M_PI), m.peak_voltage, m.pass() ? "ok" : m.limiting());
  }
}

}  // namespace

constexpr double kMaxPayloadReach = 2.0;  // m

void add_size_command(CLI::App& app) {
  static std::string trajectory = "paper", params, payload_com;
  static double payload_mass = -1, dt = 0.001;
  static bool json = false;
  auto* cmd = app.add_subcommand("size", "motor sizing for a trajectory and payload");
  cmd->add_option("--trajectory", trajectory, "paper (eq. 36) or a CSV file t,alpha,beta,gamma");
  cmd->add_option("--params", params, "parameter file (TOML), e.g. config/leg_payload.toml");
  cmd->add_option("--payload-mass", payload_mass,
                  "payload mass in kg (a point mass at --payload-com)")
      ->check(port::finite_in(0.0, 100.0));
  cmd->add_option("--payload-com", payload_com,
                  "payload centre of mass X,Y,Z in m, platform frame");
  cmd->add_option("--dt", dt, "sampling step in s")->check(port::finite_in(1e-4, 0.05));
  cmd->add_flag("--json", json, "machine-readable output");
  cmd->callback([] {
    model::Parameters<double> p = load_parameters_or_default(params);
    if (payload_mass >= 0) {
      p.payload.mass = payload_mass;
      p.payload.inertia.setZero();
      p.payload.com.setZero();
    }
    if (!payload_com.empty()) {
      const auto c = parse_triple("size: --payload-com", {payload_com});
      p.payload.com = model::Vec3<double>(c[0], c[1], c[2]);
      // A payload's centre of mass on a hip joint lies within a leg's length of O.
      if (p.payload.com.cwiseAbs().maxCoeff() > kMaxPayloadReach) {
        throw BadInput(fmt::format(
            "size: --payload-com: {} is more than the {:g} m a leg reaches from the centre O",
            payload_com, kMaxPayloadReach));
      }
    }
    const auto traj = sample_trajectory(trajectory, dt);
    const auto cases = size_all(p, traj);
    const SizingCase* pick = nullptr;
    for (std::size_t i = 1; i < cases.size() && pick == nullptr; ++i) {
      if (cases[i].pass()) pick = &cases[i];
    }
    if (json) {
      fmt::print("{{\"cases\": [");
      for (std::size_t i = 0; i < cases.size(); ++i) {
        const auto& c = cases[i];
        fmt::print(
            "{}{{\"name\": \"{}\", \"ratio\": {:g}, \"pass\": {}, \"peak_torque_Nm\": "
            "[{:.6g}, {:.6g}, {:.6g}], \"rms_torque_Nm\": [{:.6g}, {:.6g}, {:.6g}]}}",
            i ? ", " : "", c.name, c.ratio, c.pass(), c.motors[0].peak_torque,
            c.motors[1].peak_torque, c.motors[2].peak_torque, c.motors[0].rms_torque,
            c.motors[1].rms_torque, c.motors[2].rms_torque);
      }
      fmt::print("], \"smallest_passing_ratio\": {}}}\n",
                 pick ? fmt::format("{:g}", pick->ratio) : std::string("null"));
      return;
    }
    fmt::print(
        "Motor sizing: {} trajectory, payload {:.3g} kg; motor nominal {:.0f} mN*m, "
        "current limit {:g} A -> {:.0f} mN*m, supply {:g} V\n\n",
        trajectory, p.payload.mass, p.motor.nominal_torque * 1e3, p.current_limit,
        std::min(p.motor.torque_constant * p.current_limit, p.motor.stall_torque) * 1e3,
        p.supply_voltage);
    for (const auto& c : cases) print_case(c, p.motor.nominal_torque);
    if (cases[1].pass()) {
      fmt::print("\nverdict: direct drive (1:1) passes on every motor\n");
    } else if (pick != nullptr) {
      fmt::print("\nverdict: direct drive fails; the smallest gear ratio that passes is {}\n",
                 pick->name);
    } else {
      fmt::print("\nverdict: no catalogue gearhead passes: a larger motor is needed\n");
    }
  });
}

}  // namespace hip::tools
