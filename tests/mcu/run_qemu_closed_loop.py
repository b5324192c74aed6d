#!/usr/bin/env python3
"""tests/mcu/run_qemu_closed_loop.py: the production image closing the loop under QEMU. The
closed-loop emulation image (hip_stm32f405_firmware_qemu: firmware_main.cpp and main_loop.cpp on
the plain board, CAN exchanged for semihosting_can.hpp) runs in netduinoplus2 with -icount
shift=0 (1 ns of emulated time per instruction) against qemu_bridge (the three emulated EPOS4
drives and the Simbody plant, the scripted host: a whole session, enable, the paper trajectory,
a move, a move stopped midway, a jog, disable). The image logs one line per motion ("firmware: motion ..."): the node's tracking error, the moving cycle's
cost, the stack high-water mark during the motion, the ticks missed.
Asserted: the motion ran to its end, no missed tick, no fault, its RMS and maximum tracking error
within 2x of the host lockstep run's (hip-sim --lockstep --trajectory paper --out DIR), the stack
under its reserve. The tracking error compared is the one the node itself reports (the angle
between its desired and its estimated orientation, StatusSnapshot::tracking_error): the image
cannot see the plant's true pose. For the lockstep run it is worked out from its telemetry
(qd and qe columns, moving rows); its error against the true pose is printed beside it. Reported: instructions per moving cycle (the node's nanoseconds are ticks of
the logged SysTick reload, and QEMU's SysTick counts at 168 MHz), against the 168,000 of a 1 ms
period at 168 MHz, and the log's share.
The session ends with the image's cycle budget line (read from the log by check_cycle_budget.py).
Last line: mcu_closed_loop: rms_error_deg=X max_error_deg=X instructions_per_moving_cycle=N
stack_high_water_bytes=N missed_ticks=N
Usage: run_qemu_closed_loop.py QEMU ELF BRIDGE HIP_SIM LOG [--timeout S]"""
import argparse
import csv
import math
import os
import re
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from run_qemu import QEMU_CORE_HZ, instructions_per_ns  # noqa: E402

STACK_BYTES = 8192  # stm32f405.ld
MODE_MOVING = "4"   # control::Mode::kMoving (firmware/control/mode_machine.hpp)


def rotation(q):
    """R = Rz(alpha) Ry(beta) Rx(gamma) (paper eq. 4)."""
    ca, sa, cb, sb, cg, sg = (f(x) for x in q for f in (math.cos, math.sin))
    rz = [[ca, -sa, 0], [sa, ca, 0], [0, 0, 1]]
    ry = [[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]]
    rx = [[1, 0, 0], [0, cg, -sg], [0, sg, cg]]
    mul = lambda a, b: [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
    return mul(mul(rz, ry), rx)


def orientation_error(a, b):
    """The angle of R(a)^T R(b), as the firmware computes it (atan2 form)."""
    ra, rb = rotation(a), rotation(b)
    r = [[sum(ra[k][i] * rb[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
    axial = (r[2][1] - r[1][2], r[0][2] - r[2][0], r[1][0] - r[0][1])
    return math.atan2(0.5 * math.sqrt(sum(x * x for x in axial)), 0.5 * (r[0][0] + r[1][1] + r[2][2] - 1))


def lockstep_reference(hip_sim, timeout):
    """(rms, max) in degrees of desired vs estimated, and of desired vs true, over moving rows."""
    out = tempfile.mkdtemp(prefix="hip_lockstep_")
    subprocess.run([hip_sim, "--lockstep", "--trajectory", "paper", "--out", out], check=True,
                   capture_output=True, timeout=timeout)
    rows = [r for r in csv.DictReader(open(os.path.join(out, "closed_loop.csv"))) if r["mode"] == MODE_MOVING]
    est = [math.degrees(orientation_error([float(r["qd%d" % i]) for i in (1, 2, 3)],
                                          [float(r["qe%d" % i]) for i in (1, 2, 3)])) for r in rows]
    true = [float(r["err_deg"]) for r in rows]
    rms = lambda v: math.sqrt(sum(x * x for x in v) / len(v))
    return (rms(est), max(est)), (rms(true), max(true)), len(rows)


def main():
    ap = argparse.ArgumentParser()
    for name in ("qemu", "elf", "bridge", "hip_sim", "log"):
        ap.add_argument(name)
    ap.add_argument("--timeout", type=float, default=600.0)
    a = ap.parse_args()
    failures = []

    (lock_rms, lock_max), (true_rms, true_max), lock_cycles = lockstep_reference(a.hip_sim, a.timeout)
    print("host lockstep, %d moving cycles: desired vs estimated rms %.5f deg, max %.5f deg "
          "(desired vs true pose: rms %.5f, max %.5f)" % (lock_cycles, lock_rms, lock_max, true_rms, true_max))

    work = tempfile.mkdtemp(prefix="hip_qemu_loop_")
    bridge = subprocess.Popen([a.bridge, work], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if bridge.stdout.readline().strip() != "bridge: ready":
        print("FAIL: the bridge did not start")
        return 1
    cmd = [a.qemu, "-M", "netduinoplus2", "-nographic", "-monitor", "none", "-serial", "stdio",
           "-semihosting-config", "enable=on,target=native", "-icount", "shift=0,sleep=off", "-kernel",
           os.path.abspath(a.elf)]
    qemu = subprocess.Popen(cmd, cwd=work, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, errors="replace")
    lines, motion = [], None
    t_end = time.monotonic() + a.timeout
    t0 = time.monotonic()
    try:
        for line in qemu.stdout:
            line = line.rstrip("\n")
            lines.append(line)
            if line.startswith("firmware: motion ") and motion is None:
                motion = line  # the paper trajectory's; the session goes on (qemu_bridge.cpp)
            if (line.startswith("firmware: cycle budget") or line.startswith("fault:") or
                    line.startswith("firmware: fault") or time.monotonic() > t_end):
                break
    finally:
        qemu.kill()
        qemu.wait()
        bridge_out = bridge.communicate(timeout=30)[0]
    wall = time.monotonic() - t0
    out = "\n".join(lines)
    open(a.log, "w").write(out + "\n" + bridge_out)
    print(out)
    print(bridge_out.strip())
    print("emulation wall time %.1f s" % wall)

    for line in lines:
        if line.startswith("fault:") or line.startswith("firmware: fault"):
            failures.append("fault reported: " + line)
    if "can: semihosting bridge=open" not in out:
        failures.append("the image did not open the bridge")
    if not re.search(r"^bridge: done ", bridge_out, re.M):
        failures.append("the bridge ended without its last line (exit status %s)" % bridge.returncode)
    if not motion:
        failures.append("no motion line within %.0f s: the paper trajectory did not run to its end" % a.timeout)
        for f in failures:
            print("FAIL:", f)
        return 1
    f = {k: float(v) for k, v in re.findall(r"(\w+)=([0-9.]+)", motion)}
    insn_per_ns = instructions_per_ns(out)
    insn_mean = f["cycle_ns_mean"] * insn_per_ns
    insn_max = f["cycle_ns_max"] * insn_per_ns
    budget = QEMU_CORE_HZ // 1000
    print("moving cycle: %.0f instructions mean, %.0f max (%.1f %% / %.1f %% of the %d of 1 ms at 168 MHz; "
          "goal < 25000)" % (insn_mean, insn_max, 100 * insn_mean / budget, 100 * insn_max / budget, budget))
    # After each feed (the log lines' formatting, e-stop, LED) and inside the log's TX interrupt
    # (SysTick counts: 1e9 / 168e6 instructions each), per moving cycle.
    after = f["after_feed_ns_mean"] * insn_per_ns
    isr = f["log_isr_counts"] * 1e9 / QEMU_CORE_HZ / max(f["cycles"], 1)
    print("logging while moving: %.0f instructions per cycle after the feed, %.1f in the TX interrupt"
          % (after, isr))
    rms, mx = f["rms_error_deg"], f["max_error_deg"]
    print("tracking (desired vs estimated): rms %.5f deg (%.3fx lockstep), max %.5f deg (%.3fx lockstep), "
          "%d moving cycles (lockstep %d)" % (rms, rms / lock_rms, mx, mx / lock_max, f["cycles"], lock_cycles))
    if f["cycles"] < 1000:
        failures.append("the motion lasted %d cycles" % f["cycles"])
    if f["missed_ticks"]:
        failures.append("%d ticks missed while moving" % f["missed_ticks"])
    if rms > 2 * lock_rms:
        failures.append("rms error %.5f deg above 2x lockstep's %.5f" % (rms, lock_rms))
    if mx > 2 * lock_max:
        failures.append("max error %.5f deg above 2x lockstep's %.5f" % (mx, lock_max))
    if abs(f["cycles"] - lock_cycles) > 10:
        failures.append("%d moving cycles, lockstep %d: not the same motion" % (f["cycles"], lock_cycles))
    if f["stack_high_water_bytes"] >= STACK_BYTES:
        failures.append("stack high-water mark %d of %d" % (f["stack_high_water_bytes"], STACK_BYTES))
    for fl in failures:
        print("FAIL:", fl)
    print("mcu_closed_loop: rms_error_deg=%.5f max_error_deg=%.5f instructions_per_moving_cycle=%d "
          "stack_high_water_bytes=%d missed_ticks=%d" % (rms, mx, round(insn_mean), f["stack_high_water_bytes"],
                                                         f["missed_ticks"]))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
