#!/usr/bin/env python3
"""tests/mcu/check_cycle_budget.py: the production image's cost per pass of its main loop over a
whole session under QEMU, against a stored baseline. mcu.qemu_closed_loop runs the session
(boot, configure, enable, the paper trajectory with its planning and checking, a move, a second
move stopped by a hold request while it moves, a jog, disable: qemu_bridge.cpp's scripted host)
and logs the console; the image ends it with
  firmware: cycle budget passes=N mean_ns=N p99_ns=N max_ns=N worst_mode=KIND KIND=passes/mean/max...
(firmware/port/stm32f405/cycle_budget.hpp: wake-up at the tick to the end of the pass, by the
controller's mode or "planning"). The ns are converted to instructions (run_qemu.py). The
soft-float double sites reachable from the cycle come from check_soft_double.py on the same ELF.
Asserted: every figure within --tolerance of tests/baselines/mcu_cycle_budget.txt (both ways: a
regression fails, and so does an improvement nobody recorded; HIP_UPDATE_BASELINE=1 rewrites it),
the moving mean (the figure the cycle goal is about) within the tighter --moving-tolerance, no
double site, and the stop request sent mid-move (the bridge's stopped_midway=1: the stop's
planning, TrajectoryPlayer::stop_at, is one of the moving passes measured). Printed: the
distribution per kind and the cycle goal (every cycle under 50,000 instructions, the moving mean
under 12,000, no double site) as met or not.
Last line: mcu_cycle_budget: max_instructions=N p99_instructions=N mean_instructions=N
worst_mode=NAME soft_double_sites_in_cycle=N
Usage: check_cycle_budget.py LOG OBJDUMP ELF BASELINE [--tolerance F] [--moving-tolerance F]"""
import argparse
import os
import re
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from run_qemu import instructions_per_ns  # noqa: E402

GOAL_MAX, GOAL_MOVING_MEAN = 50_000, 12_000
KEYS = ("max_instructions", "p99_instructions", "mean_instructions", "moving_mean_instructions")


def main():
    ap = argparse.ArgumentParser()
    for name in ("log", "objdump", "elf", "baseline"):
        ap.add_argument(name)
    ap.add_argument("--tolerance", type=float, default=0.15)
    ap.add_argument("--moving-tolerance", type=float, default=0.03)
    a = ap.parse_args()
    if not os.path.exists(a.log):
        print("FAIL: no log %s (mcu.qemu_closed_loop writes it)" % a.log)
        return 1
    console = open(a.log, errors="replace").read()
    line = next((ln for ln in console.splitlines() if ln.startswith("firmware: cycle budget")), None)
    scale = instructions_per_ns(console)
    if line is None or scale is None:
        print("FAIL: the session did not end (no cycle budget line or no tick line in %s)" % a.log)
        return 1
    fields = dict(re.findall(r"(\w+)=(\S+)", line))
    kinds = {k: tuple(int(x) for x in v.split("/")) for k, v in fields.items() if v.count("/") == 2}
    insn = lambda ns: round(int(ns) * scale)
    got = {"max_instructions": insn(fields["max_ns"]), "p99_instructions": insn(fields["p99_ns"]),
           "mean_instructions": insn(fields["mean_ns"]),
           "moving_mean_instructions": insn(kinds.get("moving", (0, 0, 0))[1])}
    print("passes %s over the session; instructions per pass (wake-up to the end of the pass):"
          % fields["passes"])
    print("  %-12s %7s %9s %9s" % ("kind", "passes", "mean", "max"))
    for k, (n, mean, mx) in kinds.items():
        print("  %-12s %7d %9d %9d" % (k, n, insn(mean), insn(mx)))
    print("  all: mean %d, p99 %d, max %d (worst: %s)" % (got["mean_instructions"], got["p99_instructions"],
                                                          got["max_instructions"], fields["worst_mode"]))

    soft = subprocess.run([sys.executable, os.path.join(os.path.dirname(os.path.abspath(__file__)), "check_soft_double.py"),
                           a.objdump, a.elf], capture_output=True, text=True)
    m = re.search(r"soft_double: sites_in_cycle=(\d+)", soft.stdout)
    if not m:
        print(soft.stdout + soft.stderr)
        print("FAIL: check_soft_double.py gave no figure")
        return 1
    sites = int(m.group(1))

    failures = []
    if not re.search(r"^bridge: done .*stopped_midway=1", console, re.M):
        failures.append("the session's stop request did not arrive while the second move was moving "
                        "(no 'stopped_midway=1' in the bridge's last line)")
    if sites:
        print(soft.stdout)
        failures.append("%d soft-float double sites reachable from the cycle" % sites)
    if os.environ.get("HIP_UPDATE_BASELINE") == "1":
        with open(a.baseline, "w") as out:
            out.write("# mcu.cycle_budget: instructions per main-loop pass of the production image over the\n"
                      "# QEMU session (tests/mcu/check_cycle_budget.py); asserted within +-%d %%, the moving\n"
                      "# mean within +-%d %%\n" % (round(100 * a.tolerance), round(100 * a.moving_tolerance)))
            for k in KEYS:
                out.write("%s=%d\n" % (k, got[k]))
        print("baseline written: %s" % a.baseline)
    elif not os.path.exists(a.baseline):
        failures.append("missing baseline %s (HIP_UPDATE_BASELINE=1 to create it)" % a.baseline)
    else:
        base = dict(re.findall(r"^(\w+)=(\d+)$", open(a.baseline).read(), re.M))
        for k in KEYS:
            b = int(base[k])
            tol = a.moving_tolerance if k == "moving_mean_instructions" else a.tolerance
            lo, hi = b * (1 - tol), b * (1 + tol)
            state = "ok" if lo <= got[k] <= hi else "OUTSIDE"
            print("  %-26s %7d  baseline %7d (%.0f..%.0f) %s" % (k, got[k], b, lo, hi, state))
            if state != "ok":
                failures.append("%s %d outside %.0f..%.0f (baseline %d)" % (k, got[k], lo, hi, b))

    met = lambda ok: "met" if ok else "NOT met"
    print("goal: every cycle < %d instructions: %s (max %d); moving mean < %d: %s (%d); "
          "no soft-double site: %s (%d)" % (GOAL_MAX, met(got["max_instructions"] < GOAL_MAX), got["max_instructions"],
                                            GOAL_MOVING_MEAN, met(got["moving_mean_instructions"] < GOAL_MOVING_MEAN),
                                            got["moving_mean_instructions"], met(sites == 0), sites))
    for f in failures:
        print("FAIL:", f)
    print("mcu_cycle_budget: max_instructions=%d p99_instructions=%d mean_instructions=%d worst_mode=%s "
          "soft_double_sites_in_cycle=%d" % (got["max_instructions"], got["p99_instructions"], got["mean_instructions"],
                                             fields["worst_mode"], sites))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
