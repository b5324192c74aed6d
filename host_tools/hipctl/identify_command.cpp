// host_tools/hipctl/identify_command.cpp: `hipctl identify --recording FILE.csv --out DIR
// [--params FILE] [--png]`, or without --recording `hipctl identify --bus BUS --out DIR [--period
// S --harmonics N --seed N]`, the excitation run on the rig (identify_rig.hpp), which also writes
// DIR/identify_recording.csv (a recording --recording fits again) and DIR/identify_excitation.csv
// (the table it ran). The fit of sim/identify on a recording made elsewhere: a CSV with
// columns t, theta1..3 (link angles, rad) and the drives' actual motor torques as tau1..3 or
// taum1..3 (N m; hip-sim's telemetry CSV has them). Writes DIR/identified.toml (what hip-firmware
// --config takes), DIR/identify_report.txt (base parameters with standard deviations, residual)
// and DIR/identify_torques.csv (measured against predicted; a PNG with --png).
#include <fmt/core.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "firmware/model/params_toml.hpp"
#include "firmware/port/linux/cli_checks.hpp"
#include "hal/linux/text_file.hpp"
#include "host_tools/hipctl/bus_arg.hpp"
#include "host_tools/hipctl/cli_error.hpp"
#include "host_tools/hipctl/commands.hpp"
#include "host_tools/hipctl/identify_rig.hpp"
#include "host_tools/hipctl/model_io.hpp"
#include "sim/identify/fit.hpp"
#include "sim/identify/recording.hpp"
#include "sim/identify/report.hpp"

namespace hip::tools {
namespace {

// A recording is far longer than any table or config (hours of telemetry rows), so its limit is
// its own; a device, a FIFO or a directory is refused like every input file (text_file.hpp).
constexpr std::size_t kMaxRecordingBytes = std::size_t{256} << 20;

identify::Recording read_recording(const std::string& path) {
  const hal::TextFileResult file = hal::read_text_file(path, "recording", kMaxRecordingBytes);
  if (!file) throw BadInput(file.error);
  std::istringstream f(file.text);
  std::string line;
  if (!std::getline(f, line)) throw BadInput(fmt::format("{}: empty (no header line)", path));
  std::map<std::string, std::size_t> col;
  {
    std::istringstream h(line);
    std::string name;
    for (std::size_t i = 0; std::getline(h, name, ','); ++i) col[name] = i;
  }
  const char* tau_prefix = col.count("taum1") ? "taum" : "tau";
  std::vector<std::string> need = {"t", "theta1", "theta2", "theta3"};
  for (int i = 1; i <= 3; ++i) need.push_back(tau_prefix + std::to_string(i));
  for (const auto& n : need)
    if (!col.count(n))
      throw BadInput(
          fmt::format("{}: no column {} (needs t, theta1..3, tau1..3 or taum1..3)", path, n));
  identify::Recording r;
  for (std::size_t row = 2; std::getline(f, line); ++row) {
    std::vector<std::string> fields;
    std::istringstream in(line);
    for (std::string v; std::getline(in, v, ',');) fields.push_back(v);
    double v[7];
    for (std::size_t k = 0; k < need.size(); ++k) {
      const std::size_t c = col[need[k]];
      std::size_t used = 0;
      try {
        if (c >= fields.size()) throw std::invalid_argument("missing");
        v[k] = std::stod(fields[c], &used);
      } catch (const std::exception&) {
        throw BadInput(fmt::format("{}:{}: column {} is not a number", path, row, need[k]));
      }
      if (used != fields[c].size() || !std::isfinite(v[k]))
        throw BadInput(fmt::format("{}:{}: column {} is not a finite number", path, row, need[k]));
    }
    r.t.push_back(v[0]);
    r.theta.emplace_back(v[1], v[2], v[3]);
    r.tau.emplace_back(v[4], v[5], v[6]);
  }
  return r;
}

// The fit and its outputs, the same for a recording and for a rig run.
// validation: another run's recording (the rig's validation run) the fit is judged on too.
void fit_and_write(const identify::Recording& rec, const std::string& source,
                   const model::Parameters<double>& nominal, const std::string& out, bool png,
                   const identify::Recording* validation = nullptr) {
  std::vector<identify::Sample> samples;
  try {
    samples = identify::prepare_samples(rec);
  } catch (const std::invalid_argument& e) {
    throw BadInput(fmt::format("{}: {}", source, e.what()));
  }
  const identify::BaseParameters b = identify::find_base_parameters(nominal);
  identify::FitResult f;
  try {
    f = identify::fit_parameters(b, samples, nominal);
  } catch (const std::invalid_argument& e) {  // too short for the band limit or the parameters
    throw BadInput(fmt::format("{}: {}", source, e.what()));
  }
  const auto predicted = identify::predict(f.phi, b.known, samples);
  const identify::TorqueError err = identify::torque_error(predicted, samples);
  std::vector<identify::RunError> runs{{"recorded", err}};
  if (validation != nullptr) {
    std::vector<identify::Sample> v;
    try {
      v = identify::prepare_samples(*validation);
    } catch (const std::invalid_argument& e) {
      throw Failure(fmt::format("the validation run's recording: {}", e.what()));
    }
    runs.push_back({"validation", identify::torque_error(identify::predict(f.phi, b.known, v), v)});
  }
  const std::string report = identify::fit_report(b, f, runs);
  auto write = [](const std::string& path, const std::string& text) {
    std::ofstream o(path, std::ios::binary);
    o << text;
    if (!o) throw Failure(fmt::format("cannot write {}", path));
  };
  if (!f.inconsistency.empty())
    throw Failure("the fit is not physically consistent: " + f.inconsistency);
  write(out + "/identified.toml", model::to_toml(f.parameters));
  write(out + "/identify_report.txt", report);
  write(out + "/identify_torques.csv", identify::torque_csv(samples, predicted));
  if (png)
    run_plot({out + "/identify_torques.csv", out + "/identify_torques.png", "--x", "t", "--panel",
              "motor 1 (N m)=tau1,pred1", "--panel", "motor 2 (N m)=tau2,pred2", "--panel",
              "motor 3 (N m)=tau3,pred3", "--title",
              "Recording: measured (tau) and identified model's (pred) motor torques"});
  fmt::print("{}wrote {}/identified.toml\n", report, out);
}

}  // namespace

void add_identify_command(CLI::App& app) {
  static std::string recording, out, params;
  static bool png = false;
  static RigIdentifyOptions rig{kDefaultBus};
  auto* cmd = app.add_subcommand(
      "identify",
      "fit the base inertial parameters and friction to a recording, or run the excitation on "
      "the rig (--bus) and fit that");
  auto* rec_opt =
      cmd->add_option("--recording", recording, "CSV with t, theta1..3 and tau1..3 (or taum1..3)");
  auto* bus_opt = cmd->add_option("--bus", rig.bus,
                                  std::string(kBusHelp) + " (without --recording: run on the rig)");
  rec_opt->excludes(bus_opt);
  cmd->add_option("--period", rig.period, "rig run: the excitation's period in s")
      ->capture_default_str()
      ->check(port::finite_in(0.5, 6.5, "seconds"));
  cmd->add_option("--periods", rig.periods,
                  "rig run: periods of the excitation in each run (the fit needs about 3 s)")
      ->capture_default_str()
      ->check(CLI::Range(1, 8));
  cmd->add_option("--harmonics", rig.harmonics, "rig run: the excitation's harmonics")
      ->capture_default_str()
      ->check(CLI::Range(1, 8));
  static const std::map<std::string, RigTorqueSource> sources{
      {"commanded", RigTorqueSource::kCommanded}, {"actual", RigTorqueSource::kActual}};
  cmd->add_option("--torque", rig.torque,
                  "rig run: the torques fitted: commanded (one run, the joint stays enabled) or "
                  "actual (the drives' 6077, three runs with a disable between: needs holding "
                  "brakes)")
      ->transform(CLI::CheckedTransformer(sources, CLI::ignore_case))
      ->default_str("commanded");
  cmd->add_option("--seed", rig.seed, "rig run: the excitation search's seed")
      ->capture_default_str();
  cmd->add_option("--timeout", rig.timeout, "rig run: seconds to wait for each answer")
      ->capture_default_str()
      ->check(port::timeout_seconds());
  cmd->add_option("--out", out,
                  "directory for identified.toml, identify_report.txt, identify_torques.csv")
      ->required();
  cmd->add_option("--params", params, "the nominal parameter file (TOML) the fit starts from");
  cmd->add_flag("--png", png, "also plot measured against predicted torques");
  cmd->callback([] {
    if (const std::string e = hal::check_output_path(out + "/identified.toml", "output file");
        !e.empty())
      throw BadInput("--out: " + e);
    const auto nominal = load_parameters_or_default(params);
    if (!recording.empty())
      return fit_and_write(read_recording(recording), recording, nominal, out, png);
    const RigIdentifyResult r = run_rig_identification(rig, nominal, out);
    fit_and_write(r.recording, out + "/identify_recording.csv", nominal, out, png,
                  r.validation.t.empty() ? nullptr : &r.validation);
  });
}

}  // namespace hip::tools
