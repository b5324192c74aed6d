// tests/host_tools/test_hipctl_model.cpp: hipctl's calculators (ik, fk, jacobian, torque) run as
// a user runs them: the printed numbers agree with the model, the JSON has the documented shape,
// and every kind of bad input gives one line on stderr and exit code 2.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <regex>
#include <sstream>
#include <vector>

#include "firmware/model/jacobian.hpp"
#include "firmware/model/kinematics.hpp"
#include "firmware/model/workspace.hpp"
#include "tests/host_tools/run_command.hpp"

namespace {

using hip::test::run_command;
const std::string kHipctl = HIPCTL_PATH;

std::vector<double> numbers_in(const std::string& s) {
  static const std::regex num(R"([-+]?[0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)");
  std::vector<double> out;
  for (auto it = std::sregex_iterator(s.begin(), s.end(), num); it != std::sregex_iterator(); ++it)
    out.push_back(std::stod(it->str()));
  return out;
}

int line_count(const std::string& s) {
  int n = 0;
  for (char c : s) n += (c == '\n');
  return n;
}

TEST(HipctlModel, IkJsonMatchesModelAndFkInvertsIt) {
  const auto ik = run_command(kHipctl + " ik --json 0.1 -0.2 0.3");
  ASSERT_EQ(ik.exit_code, 0) << ik.err;
  EXPECT_TRUE(ik.out.starts_with("{\"theta\": [")) << ik.out;
  const auto theta = numbers_in(ik.out);
  ASSERT_EQ(theta.size(), 3u);
  const auto model_ik = hip::model::inverse_kinematics<double>({0.1, -0.2, 0.3});
  for (int i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(theta[i], model_ik.theta(i));

  std::ostringstream cmd;
  cmd.precision(17);
  cmd << kHipctl << " fk --json " << theta[0] << " " << theta[1] << " " << theta[2];
  const auto fk = run_command(cmd.str());
  ASSERT_EQ(fk.exit_code, 0) << fk.err;
  EXPECT_TRUE(fk.out.starts_with("{\"q\": [")) << fk.out;
  const auto q = numbers_in(fk.out);
  ASSERT_EQ(q.size(), 3u);
  EXPECT_NEAR(q[0], 0.1, 1e-12);
  EXPECT_NEAR(q[1], -0.2, 1e-12);
  EXPECT_NEAR(q[2], 0.3, 1e-12);
}

TEST(HipctlModel, DegreesInAndOut) {
  const auto r = run_command(kHipctl + " ik --deg --json 10,20,-30");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto theta = numbers_in(r.out);
  const double d = M_PI / 180.0;
  const auto m = hip::model::inverse_kinematics<double>({10 * d, 20 * d, -30 * d});
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(theta[i], m.theta(i) / d, 1e-12);
  EXPECT_NEAR(theta[2], -10.0, 1e-12);  // theta_3 = -alpha exactly (paper eq. 1)
}

TEST(HipctlModel, JacobianJsonIsRowMajorJ) {
  const auto r = run_command(kHipctl + " jacobian --json 0.2 0.1 -0.15");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.out.starts_with("{\"J\": [[")) << r.out;
  const auto v = numbers_in(r.out);
  ASSERT_GE(v.size(), 9u);
  const hip::model::Vec3<double> q(0.2, 0.1, -0.15);
  const auto jac = hip::model::jacobians(hip::model::inverse_kinematics(q).theta, q);
  for (int r2 = 0; r2 < 3; ++r2)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(v[3 * r2 + c], jac.J(r2, c), 1e-14);
}

TEST(HipctlModel, BadInputIsOneLineAndExitTwo) {
  const std::vector<std::string> bad = {
      " ik a b c",                   // non-number
      " ik 0.1 0.2",                 // too few values
      " ik 0 1.5707963267948966 0",  // singular pose: S_3 parallel to N_3
      " fk 0.1 0.2 nan",             // not finite
      " torque --csv /tmp/x.csv --params /nonexistent/params.toml",  // missing file
      " torque --trajectory circle --csv /tmp/x.csv",                // unknown trajectory
      " identify --recording /nonexistent/rec.csv --out /tmp",       // missing recording
  };
  for (const auto& args : bad) {
    const auto r = run_command(kHipctl + args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.err;
    EXPECT_EQ(line_count(r.err), 1) << args << ": " << r.err;
    EXPECT_TRUE(r.err.starts_with("hipctl: error: ")) << args << ": " << r.err;
  }
}

// A recording the recording filter takes but too short for the fit's band limit (0.5 s; the
// 4 Hz window needs 1 s of filtered samples): refused naming the file, not a crash.
TEST(HipctlModel, IdentifyRefusesARecordingTooShortForTheBandLimit) {
  const std::string csv =
      ::testing::TempDir() + "/hipctl_short_" + std::to_string(::getpid()) + ".csv";
  {
    std::ofstream o(csv);
    o << "t,theta1,theta2,theta3,tau1,tau2,tau3\n";
    for (int k = 0; k < 500; ++k) o << 1e-3 * k << ",0,0,0,0.1,0,0\n";
  }
  const auto r =
      run_command(kHipctl + " identify --recording " + csv + " --out " + ::testing::TempDir());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(line_count(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(csv + ": band limit: 88 samples"), std::string::npos) << r.err;
  std::remove(csv.c_str());
}

TEST(HipctlModel, TorqueCsvHasDocumentedColumnsAndOneMillisecondRows) {
  const std::string csv =
      ::testing::TempDir() + "/hipctl_torque_" + std::to_string(::getpid()) + ".csv";
  const auto r = run_command(kHipctl + " torque --trajectory paper --csv " + csv);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string text = hip::test::slurp(csv);
  std::istringstream in(text);
  std::string header;
  std::getline(in, header);
  for (const char* col : {"t", "alpha", "beta", "gamma", "theta1", "theta3", "dtheta1", "ddtheta3",
                          "tau1", "tau2", "tau3"}) {
    EXPECT_NE(header.find(col), std::string::npos) << col;
  }
  EXPECT_EQ(line_count(text), 8002);  // header + t = 0, 0.001, ..., 8.000
  std::string row;
  std::getline(in, row);
  std::getline(in, row);
  EXPECT_TRUE(row.starts_with("0.001000,")) << row;
  std::remove(csv.c_str());
}

TEST(HipctlModel, TorqueTakesATrajectoryFileAsRunDoes) {
  const std::string dir =
      ::testing::TempDir() + "/hipctl_torque_file_" + std::to_string(::getpid());
  const std::string table = dir + ".table.csv", csv = dir + ".csv";
  {
    std::ofstream f(table);
    f << "t,alpha,beta,gamma\n0,0,0,0\n0.5,0.1,-0.05,0.02\n1,0.1,-0.05,0.02\n";
  }
  const auto r = run_command(kHipctl + " torque --trajectory " + table + " --dt 0.01 --csv " + csv);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string text = hip::test::slurp(csv);
  EXPECT_EQ(line_count(text), 102);  // header + t = 0, 0.01, ..., 1.00
  std::istringstream in(text);
  std::string header, row;
  std::getline(in, header);
  std::getline(in, row);
  EXPECT_TRUE(row.starts_with("0.000000,0")) << row;
  std::remove(table.c_str());
  std::remove(csv.c_str());
}

}  // namespace

namespace {

double json_number_after(const std::string& s, const std::string& key, std::size_t from = 0) {
  const auto k = s.find("\"" + key + "\": ", from);
  if (k == std::string::npos) return NAN;
  return std::stod(s.substr(k + key.size() + 4));
}

TEST(HipctlModel, WorkspaceReachIsWhereTheMarginCrossesTheThreshold) {
  const auto r = run_command(kHipctl + " workspace --json --grid 11");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto flex = r.out.find("\"name\": \"flexion\"");
  ASSERT_NE(flex, std::string::npos) << r.out;
  const double reach_deg = json_number_after(r.out, "reachable_deg", flex);
  const double claimed_deg = json_number_after(r.out, "claimed_deg", flex);
  EXPECT_DOUBLE_EQ(claimed_deg, 130.0);
  const double d = M_PI / 180.0;
  // Flexion is -beta (workspace.hpp); the reported reach is where the margin crosses 0.1.
  EXPECT_GE(hip::model::singularity_margin<double>({0, -(reach_deg - 0.01) * d, 0}), 0.1);
  EXPECT_LT(hip::model::singularity_margin<double>({0, -(reach_deg + 0.01) * d, 0}), 0.1);
  const bool fully = r.out.find("\"table1_fully_reachable\": true") != std::string::npos;
  EXPECT_EQ(fully, reach_deg >= 130.0);
}

TEST(HipctlModel, WorkspaceWritesAMarginMap) {
  const std::string png = ::testing::TempDir() + "/ws_" + std::to_string(::getpid()) + ".png";
  const auto r = run_command(kHipctl + " workspace --grid 5 --png " + png);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string bytes = hip::test::slurp(png);
  ASSERT_GT(bytes.size(), 1000u);
  EXPECT_EQ(bytes.substr(1, 3), "PNG");
  std::remove(png.c_str());
}

}  // namespace

namespace {

std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name + "_" + std::to_string(::getpid());
  std::ofstream(path) << text;
  return path;
}

TEST(HipctlSize, LegPayloadPicksTheConfiguredGearhead) {
  // config/leg_payload.toml carries the gearhead firmware/model's sizing picked (12:1); the
  // calculator must come to the same answer from the same rule.
  const auto r = run_command(kHipctl + " size --json --params " + std::string(HIP_SOURCE_DIR) +
                             "/config/leg_payload.toml");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\"smallest_passing_ratio\": 12}"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"name\": \"direct drive 1:1\", \"ratio\": 1, \"pass\": false"),
            std::string::npos);
}

TEST(HipctlSize, HeavierPayloadNeedsALargerRatio) {
  const auto light = run_command(kHipctl + " size --json --payload-mass 1 --payload-com 0,0,-0.1");
  const auto heavy = run_command(kHipctl + " size --json --payload-mass 6 --payload-com 0,0,-0.1");
  ASSERT_EQ(light.exit_code, 0) << light.err;
  ASSERT_EQ(heavy.exit_code, 0) << heavy.err;
  const double r_light = json_number_after(light.out, "smallest_passing_ratio");
  const double r_heavy = json_number_after(heavy.out, "smallest_passing_ratio");
  EXPECT_GT(r_heavy, r_light);
}

TEST(HipctlSize, TrajectoryFileErrorsNameLineAndColumn) {
  const std::string bad = write_temp("bad_traj.csv", "t,alpha,beta,gamma\n0,0,0,0\n0.5,0.1,x,0\n");
  auto r = run_command(kHipctl + " size --trajectory " + bad);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(bad + ":3:9: beta 'x' is not a number"), std::string::npos) << r.err;

  const std::string back = write_temp("back_traj.csv", "0,0,0,0\n1,0.1,0,0\n0.5,0.2,0,0\n");
  r = run_command(kHipctl + " size --trajectory " + back);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(back + ":3:1: time 0.5 s does not increase"), std::string::npos) << r.err;

  const std::string few = write_temp("few_traj.csv", "0,0,0,0,9\n");
  r = run_command(kHipctl + " size --trajectory " + few);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(":1:9: more than 4 fields"), std::string::npos) << r.err;

  const std::string good =
      write_temp("good_traj.csv", "# a slow nod\n0 0 0 0\n1 0 0.2 0\n2 0 0 0\n");
  r = run_command(kHipctl + " size --json --trajectory " + good);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  for (const auto& p : {bad, back, few, good}) std::remove(p.c_str());
}

}  // namespace
