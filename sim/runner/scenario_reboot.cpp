// sim/runner/scenario_reboot.cpp: the policy rows for a drive that reboots and for a master that
// is replaced (fault_scenario.hpp gives the figures they report).
//   drive-reboot    while the joint holds its pose, drive 2 reboots (boot-up message, its
//                   configuration lost, power stage off). The master drops it from the cycle,
//                   configures it again (canopen_master.hpp) and puts it back with the goal
//                   "switch on disabled"; the controller latched feedback_missing and stays in
//                   fault until the user resets and enables.
//   master-restart  the firmware goes silent (the process killed) for long enough that the drives'
//                   heartbeat consumers (1016, 15 ms) time out and run their abort-connection
//                   reaction (6007 = 3 with 605A = 6: they hold the joint in Quick stop active),
//                   then a new firmware starts with nothing carried over. It finds the drives
//                   operational instead of booting (their heartbeats), takes them to
//                   pre-operational, configures them (motor data they refuse while powered is read
//                   back instead), reads their statusword and keeps them holding; the user resets
//                   (if needed) and enables (transition 16, the power never off).
#include <fmt/format.h>

#include "firmware/canopen/cia402.hpp"
#include "sim/runner/fault_scenario.hpp"

namespace hip::sim::runner {
namespace {
// Holding the pose before the fault: long enough for the hold to settle.
constexpr int kHoldBeforeCycles = 300;
// The firmware's silence in master-restart: past the drives' 15 ms consumer timeout and the
// quick-stop ramp that follows it, so that the new master finds them holding.
constexpr int kSilentCycles = 500;

// Bring-up, enable, hold; the fault comes next.
void hold_then_arm(LockstepRunner& r, ScenarioWatch& watch) {
  r.bring_up();
  r.run(kHoldBeforeCycles);
  watch.arm();
}
}  // namespace

ScenarioResult run_drive_reboot(const LockstepOptions& o) {
  LockstepRunner r(o);
  ScenarioWatch watch(r);
  ScenarioResult out;
  out.name = "drive-reboot";
  hold_then_arm(r, watch);
  r.reboot_drive(1);
  const auto& m = r.node().master();
  r.run_until([&] { return m.feedback(1).reboots > 0; }, 100,
              "the master noticing drive 2's boot-up");
  r.run_until([&] { return m.feedback(1).started && m.feedback(1).fresh; }, 5000,
              "drive 2 configured and back in the cycle after its reboot");
  const double reconfigured_s = static_cast<double>(r.now()) * 1e-9 - watch.fault_s();
  r.run(200);  // nothing re-enables it by itself
  const bool safe = r.node().controller().mode() == control::Mode::kFault &&
                    r.drive(1).state() != canopen::cia402::State::kOperationEnabled;
  out.note = fmt::format(
      "drive 2 reconfigured {:.3f} s after its boot-up, reboots counted {}; 0.2 s later {}",
      reconfigured_s, m.feedback(1).reboots,
      safe ? "still in fault and drive 2 not enabled" : "NOT in a safe mode");
  recover_by_commands(r, out);
  out.recovered = out.recovered && safe;
  watch.finish(out);
  return out;
}

ScenarioResult run_master_restart(const LockstepOptions& o) {
  LockstepRunner r(o);
  ScenarioWatch watch(r);
  ScenarioResult out;
  out.name = "master-restart";
  hold_then_arm(r, watch);
  r.stall_firmware(kSilentCycles);
  r.run(kSilentCycles);
  std::string found;
  for (int i = 0; i < 3; ++i)
    found += fmt::format("{}{}", i ? ", " : "", canopen::cia402::state_name(r.drive(i).state()));
  r.restart_firmware();
  r.run_until(
      [&] {
        const auto md = r.node().controller().mode();
        return md == control::Mode::kReady || md == control::Mode::kFault;
      },
      6000, "the restarted firmware configuring the drives it found");
  out.note =
      fmt::format("the new firmware found the drives in: {}; took them over in {:.3f} s", found,
                  static_cast<double>(r.now()) * 1e-9 - watch.fault_s() - kSilentCycles * 1e-3);
  recover_by_commands(r, out);
  watch.finish(out);
  return out;
}

}  // namespace hip::sim::runner
