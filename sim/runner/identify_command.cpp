// sim/runner/identify_command.cpp: see identify_command.hpp.
#include "sim/runner/identify_command.hpp"

#include <fmt/format.h>

#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "firmware/model/params_toml.hpp"
#include "sim/identify/report.hpp"
#include "sim/runner/identify_run.hpp"
#include "sim/runner/plot.hpp"
#include "sim/runner/telemetry_log.hpp"

namespace hip::sim::runner {
namespace {

void write_text(const std::string& path, const std::string& text) {
  write_lines(path,
              {text.substr(0, text.empty() ? 0 : text.size() - (text.back() == '\n' ? 1 : 0))});
}

void plot_torques(const std::string& csv, const std::string& png, const std::string& title) {
  run_plot_tool({csv, png, "--x", "t", "--panel", "motor 1 (N m)=tau1,pred1", "--panel",
                 "motor 2 (N m)=tau2,pred2", "--panel", "motor 3 (N m)=tau3,pred3", "--title",
                 title});
}

}  // namespace

int identify_command(const model::Parameters<double>& nominal, std::uint64_t perturbation_seed,
                     std::uint64_t seed, const std::string& out, bool plots, bool json) {
  IdentifyOptions o;
  o.perturbation_seed = perturbation_seed;
  o.lockstep_seed = seed;
  IdentifyResult r;
  try {
    r = run_identify(nominal, o);
  } catch (const LockstepStall& e) {
    std::fprintf(stderr, "hip-sim: error: %s\n", e.what());
    return 1;
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "hip-sim: error: %s\n", e.what());
    return 1;
  }
  if (!out.empty()) {
    std::filesystem::create_directories(out);
    write_text(out + "/identified.toml", model::to_toml(r.fit.parameters));
    write_text(out + "/identify_report.txt",
               identify::fit_report(
                   r.base, r.fit,
                   {{"excitation", r.excitation_error}, {"validation", r.validation_error}}));
    write_text(out + "/excitation.csv", identify::table_text(r.excitation, 0.01));
    write_text(out + "/excitation_torques.csv",
               identify::torque_csv(r.excitation_samples, r.excitation_predicted));
    write_text(out + "/validation_torques.csv",
               identify::torque_csv(r.validation_samples, r.validation_predicted));
    if (plots) {
      plot_torques(out + "/excitation_torques.csv", out + "/excitation_torques.png",
                   "Excitation run: measured (tau) and identified model's (pred) motor torques");
      plot_torques(out + "/validation_torques.csv", out + "/validation_torques.png",
                   "Validation run: measured (tau) and identified model's (pred) motor torques");
    }
  }
  if (json) {
    std::printf(
        "{\"plant_perturbation\": %llu, \"seed\": %llu, \"base_parameters\": %d, "
        "\"regressor_condition\": %.6g, "
        "\"regressor_condition_measured\": %.6g, \"excitation_period_s\": %.4g, "
        "\"excitation_harmonics\": %d, "
        "\"excitation_samples\": %zu, \"validation_samples\": %zu, \"fit_s\": %.4g, "
        "\"excitation_torque_error_pct\": %.4g, \"excitation_torque_error_pct_true_parameters\": "
        "%.4g, \"validation_torque_error_pct\": %.4g, "
        "\"validation_torque_error_pct_true_parameters\": %.4g, \"validation_peak_torque_Nm\": "
        "%.4g, \"residual_sigma_Nm\": [%.4g, %.4g, %.4g], "
        "\"rms_error_deg_identified\": %.6g, \"rms_error_deg_default_params\": %.6g, "
        "\"rms_error_deg_nominal\": %.6g, \"rms_error_deg_true_parameters\": %.6g, "
        "\"identified_to_nominal\": %.4g}\n",
        static_cast<unsigned long long>(perturbation_seed), static_cast<unsigned long long>(seed),
        r.base.rank, r.regressor_condition, r.fit.condition, r.excitation.period,
        r.excitation.harmonics(), r.excitation_samples.size(), r.validation_samples.size(), r.fit_s,
        r.excitation_error.pct_of_peak, r.excitation_error_true_parameters.pct_of_peak,
        r.validation_error.pct_of_peak, r.validation_error_true_parameters.pct_of_peak,
        r.validation_error.peak_Nm, r.fit.sigma(0), r.fit.sigma(1), r.fit.sigma(2),
        r.rms_error_deg_identified, r.rms_error_deg_default, r.rms_error_deg_nominal,
        r.rms_error_deg_true, r.rms_error_deg_identified / r.rms_error_deg_nominal);
  } else {
    std::printf("Identification in lockstep, plant perturbation seed %llu\n",
                static_cast<unsigned long long>(perturbation_seed));
    std::printf("  %-52s %10d\n", "base parameters", r.base.rank);
    std::printf("  %-52s %10.1f\n", "regressor condition (excitation, nominal model)",
                r.regressor_condition);
    std::printf("  %-52s %10.1f\n", "regressor condition (recorded samples)", r.fit.condition);
    std::printf("  %-52s %10.4f\n", "fit time (s)", r.fit_s);
    std::printf("  %-52s %10.2f\n", "torque error, excitation run (% RMS of peak)",
                r.excitation_error.pct_of_peak);
    std::printf("  %-52s %10.2f\n", "torque error, validation run (% RMS of peak)",
                r.validation_error.pct_of_peak);
    std::printf("  %-52s %10.4f\n", "paper tracking RMS, identified parameters (deg)",
                r.rms_error_deg_identified);
    std::printf("  %-52s %10.4f\n", "paper tracking RMS, default parameters (deg)",
                r.rms_error_deg_default);
    std::printf("  %-52s %10.4f\n", "paper tracking RMS, plant at the defaults (deg)",
                r.rms_error_deg_nominal);
    std::printf("  %-52s %10.4f\n", "paper tracking RMS, the plant's own parameters (deg)",
                r.rms_error_deg_true);
    std::printf("  %-52s %10.3f\n", "identified / plant at the defaults",
                r.rms_error_deg_identified / r.rms_error_deg_nominal);
    if (!out.empty())
      std::printf("  identified.toml, identify_report.txt and torque logs in %s\n", out.c_str());
  }
  return 0;
}

}  // namespace hip::sim::runner
