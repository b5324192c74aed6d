// tests/mcu/mcu_selftest_compare.cpp: compares the self-test the STM32F405 image ran under QEMU
// (float, newlib libm, Cortex-M4 FPU) with the same SelfTest run here in double, record by record.
// Usage: mcu_selftest_compare <qemu log>   (tests/mcu/run_qemu.py writes the log).
//
// Tolerances (absolute, every record, every component):
//   theta, q: 2e-5 rad; tau: 1e-3 N m; max tracking error: 1e-5 rad.
// Why these: on the host, SelfTest<float> stays within 5.4e-7 rad (theta, q) and 1.0e-5 N m (tau)
// of SelfTest<double> over the 3000 steps (the Controller cycle; 1.5e-7 rad and 1.3e-5 N m with
// the model-only cycle); the MCU differs from host float only by libm (newlib vs glibc, ~1 ulp)
// and operation order, so ~40x that margin passes any correct build. What it
// catches: a cycle that slipped one step moves theta by thetadot * 1 ms (1e-4..1e-3 rad here), a
// wrong parameter or a broken instantiation by far more, and 2e-5 rad is 1/75 of one encoder count
// (1.53 mrad), far below anything the drives could resolve.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "firmware/port/stm32f405/selftest/selftest_scenario.hpp"

namespace {

using hip::port::selftest::Record;
using hip::port::selftest::SelfTest;
using hip::port::selftest::Vec3;

constexpr double kAngleTol = 2e-5;
constexpr double kTorqueTol = 1e-3;
constexpr double kErrTol = 1e-5;

const char* g_log_path = nullptr;

float bits_to_float(const std::string& hex) {
  return std::bit_cast<float>(static_cast<std::uint32_t>(std::stoul(hex, nullptr, 16)));
}

// Parses "name=0x..,0x..,0x.." out of a record line.
bool parse_vec(const std::string& line, const std::string& name, Vec3<double>& out) {
  const auto at = line.find(" " + name + "=");
  if (at == std::string::npos) return false;
  std::istringstream in(line.substr(at + name.size() + 2));
  std::string item;
  for (int i = 0; i < 3; ++i) {
    if (!std::getline(in, item, i < 2 ? ',' : ' ')) return false;
    out(i) = bits_to_float(item);
  }
  return true;
}

struct McuRun {
  std::vector<Record<double>> records;
  bool done = false;
  std::uint32_t done_steps = 0;
  std::string plant_status;
};

McuRun read_log(const char* path) {
  McuRun run;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("selftest: record ", 0) == 0) {
      Record<double> r;
      r.step = static_cast<std::uint32_t>(std::stoul(line.substr(line.find("step=") + 5)));
      EXPECT_TRUE(parse_vec(line, "theta", r.theta)) << line;
      EXPECT_TRUE(parse_vec(line, "q", r.q)) << line;
      EXPECT_TRUE(parse_vec(line, "tau", r.tau)) << line;
      r.max_tracking_error = bits_to_float(line.substr(line.find("max_err=") + 8, 10));
      r.cycle_faults =
          static_cast<std::uint32_t>(std::stoul(line.substr(line.find("faults=") + 7)));
      run.records.push_back(r);
    } else if (line.rfind("selftest: done ", 0) == 0) {
      run.done = true;
      run.done_steps = static_cast<std::uint32_t>(std::stoul(line.substr(line.find("steps=") + 6)));
      const auto ps = line.find("plant_status=") + 13;
      run.plant_status = line.substr(ps, line.find(' ', ps) - ps);
    }
  }
  return run;
}

std::vector<Record<double>> host_run() {
  SelfTest<double> t;
  std::vector<Record<double>> out;
  while (!t.done()) {
    t.run_cycle();
    if (t.advance_plant()) out.push_back(t.record());
  }
  return out;
}

TEST(McuSelfTest, QemuRunMatchesHostDoubleWithinTolerance) {
  ASSERT_NE(g_log_path, nullptr) << "usage: mcu_selftest_compare <qemu log>";
  const McuRun mcu = read_log(g_log_path);
  ASSERT_TRUE(mcu.done) << g_log_path << ": no 'selftest: done' line (did the image finish?)";
  EXPECT_EQ(mcu.done_steps, hip::port::selftest::kSteps);
  EXPECT_EQ(mcu.plant_status, "ok");
  const std::vector<Record<double>> host = host_run();
  ASSERT_EQ(host.size(), hip::port::selftest::kSteps / hip::port::selftest::kRecordEvery);
  ASSERT_EQ(mcu.records.size(), host.size()) << "record count differs from the host run";
  double worst_angle = 0, worst_tau = 0, worst_err = 0;
  for (std::size_t i = 0; i < host.size(); ++i) {
    const Record<double>& h = host[i];
    const Record<double>& m = mcu.records[i];
    ASSERT_EQ(m.step, h.step);
    const double d_theta = (m.theta - h.theta).cwiseAbs().maxCoeff();
    const double d_q = (m.q - h.q).cwiseAbs().maxCoeff();
    const double d_tau = (m.tau - h.tau).cwiseAbs().maxCoeff();
    const double d_err = std::abs(m.max_tracking_error - h.max_tracking_error);
    EXPECT_LE(d_theta, kAngleTol) << "step " << h.step;
    EXPECT_LE(d_q, kAngleTol) << "step " << h.step;
    EXPECT_LE(d_tau, kTorqueTol) << "step " << h.step;
    EXPECT_LE(d_err, kErrTol) << "step " << h.step;
    EXPECT_EQ(m.cycle_faults, h.cycle_faults) << "step " << h.step;
    worst_angle = std::max({worst_angle, d_theta, d_q});
    worst_tau = std::max(worst_tau, d_tau);
    worst_err = std::max(worst_err, d_err);
  }
  // The loop must actually track: a cycle that did nothing would also "agree" at zero torque.
  EXPECT_LT(host.back().max_tracking_error, 5e-3);
  EXPECT_GT(host.back().theta.cwiseAbs().maxCoeff(), 0.05);
  std::printf(
      "mcu_vs_host: records=%zu max_angle_diff_rad=%.3g (tol %.0e) max_tau_diff_Nm=%.3g "
      "(tol %.0e) max_tracking_err_diff_rad=%.3g (tol %.0e) host_max_tracking_err_rad=%.3g\n",
      host.size(), worst_angle, kAngleTol, worst_tau, kTorqueTol, worst_err, kErrTol,
      host.back().max_tracking_error);
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  if (argc > 1) g_log_path = argv[1];
  return RUN_ALL_TESTS();
}
