// host_tools/hipctl/identify_rig.hpp: `hipctl identify --bus BUS` without a recording: the
// identification run on a rig (or hip-sim in real time), through the host protocol only.
//
// The periodic excitation (sim/identify/excitation.hpp, designed here for --period and
// --harmonics) is uploaded once as the controller's trajectory table. Two sources of the motor
// torques the fit takes (--torque):
//
// commanded (the default): one run, the torques the controller commanded. In cyclic synchronous
// torque the drive's 25 kHz current loop tracks the command (pdo_layout.hpp says why the command
// is the controller's torque estimate), so the commanded torque is the motor's, bar the current
// loop's error. A second run, a random series of another period (the validation run, as
// hip-sim --identify's), is recorded the same way and the fit judged on it. The joint stays
// enabled throughout: it is enabled if it was not, and it is left
// enabled, holding the excitation's start pose (a rig without holding brakes would drop the leg
// at a disable: the person at the bench disables it when it is supported). The recording the fit
// takes is the one period of the excitation, found in the capture by aligning the measured motor
// angles with the excitation's planned ones (the run's start after the arm varies by a few cycles;
// the approach and the stop around it are left out).
//
// actual: the drives' actual torque (6077), measured, so the current loop's error is in the
// data too. It needs holding brakes (the nominal parameters' [brake] fitted), since the joint is
// disabled between runs, and is refused without. The excitation runs three times, one drive's
// actual torque per run: the cyclic bus has room for 6077 from one drive at a time
// (firmware/canopen/pdo_layout.hpp), so before run k the drives are disabled and drive k made the
// torque probe (its TPDO1 remapped). Each run is captured at 1 kHz (capture_service.hpp) and
// fetched with only the parts the fit needs: measured angles and the actual torques. The runs are
// aligned on their measured angles (the excitation repeats exactly; the run's start after the
// arm differs by a few cycles), and the recording the fit takes is their mean state with motor
// k's torque from run k, over the stretch where the three agree (each run approaches the start
// from where the disabled joint rested, a pose that differs between runs on a joint without a
// holding brake). At the end the drives are disabled and the probe is off.
#pragma once

#include <cstdint>
#include <string>

#include "firmware/model/parameters.hpp"
#include "sim/identify/recording.hpp"

namespace hip::tools {

enum class RigTorqueSource { kCommanded, kActual };

struct RigIdentifyOptions {
  std::string bus;
  RigTorqueSource torque = RigTorqueSource::kCommanded;
  double period = 4.0;  // s, one period of the excitation
  int periods = 1;      // periods in each run (the fit needs about 3 s of excitation)
  int harmonics = 4;
  std::uint64_t seed = 1;
  double timeout = 0.5;  // s, for each answer
};

struct RigIdentifyResult {
  identify::Recording recording;    // what the fit takes (also written as identify_recording.csv)
  identify::Recording validation;   // commanded: the validation run's (empty for actual)
  double validation_condition = 0;  // the validation series' condition number (commanded)
  double condition = 0;             // the excitation's planned condition number
  double repeat_rms = 0;            // rad: RMS difference of the aligned runs' angles from the mean
                                    // (actual)
  double plan_rms = 0;              // rad: RMS difference of the recording's angles from the plan
  int shifts[3] = {0, 0, 0};        // cycles: each run's alignment to the first (actual); [0]: the
                                    // excitation's first cycle in the capture (commanded)
  double fetch_s = 0;               // s, the runs and their fetches (commanded: the excitation's)
  std::size_t filled = 0;           // cycles filled: missed by the controller, and (actual) without
                                    // the actual torque (late TPDOs)
  std::size_t trimmed = 0;          // captured cycles left out: the approach, the rest around the
                                    // excitation (and where the actual path's runs differ)
};

RigIdentifyResult run_rig_identification(const RigIdentifyOptions& o,
                                         const model::Parameters<double>& nominal,
                                         const std::string& out_dir);

}  // namespace hip::tools
