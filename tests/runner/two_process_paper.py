#!/usr/bin/env python3
"""tests/runner/two_process_paper.py HIP_FIRMWARE HIP_SIM [ATTEMPTS]: the paper trajectory (eq. 36,
8 s after the firmware's approach) with hip-firmware and hip-sim as two real-time processes over
the software bus (UDP multicast on loopback; CMake runs this in a network namespace of its own,
tests/hal/run_in_netns.sh), tracking compared with lockstep in the same run.

1. Lockstep first: `hip-sim --lockstep --trajectory paper --json` gives the reference RMS and max
   orientation error after the approach.
2. `hip-sim --bus BUS --pose-log P` (under chrt -f 70 when root: a 10 kHz loop on a loaded machine
   otherwise falls behind) emulates the drives and the plant and logs the TRUE pose every 1 ms with
   CLOCK_MONOTONIC stamps; `hip-firmware --bus BUS --auto-enable --trajectory paper
   --stop-after-trajectory --telemetry T` (SCHED_FIFO by itself) runs the trajectory, logs every
   cycle's DESIRED pose with the same clock (t_mono_ns) and shuts down cleanly when it is done.
3. The join: each firmware cycle in the main phase (phase 2, the same samples as lockstep's)
   pairs its q_desired with the true q at the cycle's SYNC: hip-sim logs the pose at every SYNC's
   arrival (realtime_sim.hpp: the instant the drives latch), the firmware logs the cycle's step
   time, STEP_OFFSET_NS after it sent the SYNC (NodeConfig::step_time_offset). Lockstep pairs them
   the same way (lockstep_runner.hpp). The error is the angle of R(q_desired)^T R(q_true),
   R = Rz(alpha) Ry(beta) Rx(gamma) (paper eq. 4).
Asserted: no supervisor fault, at least 7,900 main-phase samples, RMS and max error each within
BOUND (2x, the real-time goal) of lockstep's, the drives disabled at exit (clean shutdown, exit 0).
Reported, never asserted:
TPDOs missed, hip-firmware's jitter and deadline misses, the feedback timing, hip-sim's lag.

A stall of the machine over STALL_MS (this 2-core VM freezes a vCPU for ~100 ms now and then
while it is loaded; no priority inside the guest prevents it) may rightly trip the supervision:
the drives' 15 ms heartbeat consumer sees a gap of the stall plus up to one 5 ms heartbeat period,
the controller's feedback tolerance is 10 periods on the software bus. It shows as the firmware's
longest period (its jitter line's largest |period - nominal| plus the nominal 1 ms) or hip-sim's
worst lag. Such a fault is excused, as does a firmware thread starved of the CPU
(STARVED_MISSES deadline misses and skipped ticks while hip-sim answered every TPDO in time: seen
once in CI on this shared machine, feedback_missing). A stall over SPOIL_MS (6 periods in which
nothing controls the joint and the drives hold the last torque) may push the maximum error past
the bound: a 9.3 ms one in CI gave 0.092 deg, 2.6x. Such attempts are reported with what spoiled
them and retried, up to ATTEMPTS (default 4) in all while the run is under ~40 s. A fault at
start-up (before the trajectory moves the joint, or in its first STARTUP_S seconds) is what a
start-up regression looks like: it is excused only by a stall over STALL_MS (not by starvation or
a shorter one), and fails at once otherwise; so does a fault or a missed bound without a stall,
and so does a run where every attempt was spoiled (the figures were not measured: that is not a
pass). Each
attempt's firmware and simulator logs are printed. Stalls up to 5 periods must not spoil the figures: the controller integrates the
time that really passed (firmware/control/controller.hpp; test_closed_loop's
PaperTrajectoryThroughFirmwareStalls: 5-period stalls once a second, max 0.041 deg in lockstep).
"""
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

# A stall longer than this may trip a supervision: the drives' heartbeat consumer time (1016, 15 ms,
# firmware/canopen/drive_config.hpp) less the controller's heartbeat period (5 ms,
# canopen_master.hpp), and the software bus's feedback tolerance (10 periods) less the one period a
# gap can straddle, whichever is shorter.
STALL_MS = 9.0
PERIOD_MS = 1.0  # the control period: the jitter line gives |period - nominal|
BOUND = 2.0  # RMS and max error against lockstep's: the real-time goal, asserted
SPOIL_MS = 6.0  # a stall longer than this (no firmware step for 6 periods) may excuse a missed bound
STARVED_MISSES = 40  # deadline misses + skipped ticks of a starved firmware thread (a good run has fewer)
STEP_OFFSET_NS = 500_000  # the control step after the SYNC: NodeConfig::step_time_offset, firmware/app/node_config.hpp
SYNC_ARRIVAL_MAX_NS = 500_000  # a pose row later than this after the SYNC's send is another SYNC's
STARTUP_S = 3.0  # a fault this soon after the firmware started is a start-up fault, never excused


def rot(q):
    a, b, g = q
    ca, sa, cb, sb, cg, sg = math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(g), math.sin(g)
    return [[ca * cb, ca * sb * sg - sa * cg, ca * sb * cg + sa * sg],
            [sa * cb, sa * sb * sg + ca * cg, sa * sb * cg - ca * sg],
            [-sb, cb * sg, cb * cg]]


def angle_between(qa, qb):
    """The angle of Ra^T Rb in the atan2 form of firmware/model/orientation_error.hpp."""
    ra, rb = rot(qa), rot(qb)
    r = [[sum(ra[k][i] * rb[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
    axial = (r[2][1] - r[1][2], r[0][2] - r[2][0], r[1][0] - r[0][1])
    return math.atan2(0.5 * math.sqrt(sum(x * x for x in axial)), 0.5 * (r[0][0] + r[1][1] + r[2][2] - 1.0))


def read_csv(path):
    with open(path) as f:
        head = f.readline().strip().split(",")
        return head, [line.strip().split(",") for line in f if line.strip()]


def tracking(fw_csv, pose_csv):
    head, rows = read_csv(fw_csv)
    col = {n: i for i, n in enumerate(head)}
    _, poses = read_csv(pose_csv)
    pt = [int(p[0]) for p in poses]
    pq = [[float(v) for v in p[1:4]] for p in poses]
    errs = []
    j = 0
    for r in rows:
        if int(r[col["phase"]]) != 2:
            continue
        # The firmware sends the cycle's SYNC at t_sent (its cycle start); hip-sim logs the pose at
        # that SYNC's arrival, tens of us later: the first pose row at or after t_sent.
        t_sent = int(r[col["t_mono_ns"]]) - STEP_OFFSET_NS
        while j < len(pt) and pt[j] < t_sent:
            j += 1
        if j >= len(pt) or pt[j] - t_sent > SYNC_ARRIVAL_MAX_NS:
            continue  # no pose at this SYNC (hip-sim stopped first, or the SYNC was lost): not a sample
        qd = [float(r[col["q_d%d" % (i + 1)]]) for i in range(3)]
        errs.append(math.degrees(angle_between(qd, pq[j])))
    if not errs:
        return 0, 0.0, 0.0
    return len(errs), math.sqrt(sum(e * e for e in errs) / len(errs)), max(errs)


def starved(fw_err):
    """The firmware's own thread did not get the CPU: many deadline misses and skipped ticks, and
    TPDOs read after the collection deadline although hip-sim queued every one of them in time."""
    m = re.search(r"deadline misses (\d+) \(skipped ticks (\d+)\)", fw_err)
    late = re.search(r"(\d+) read after the \d+ us collection deadline \((\d+) of them answered late\)", fw_err)
    misses = int(m.group(1)) + int(m.group(2)) if m else 0
    return misses >= STARVED_MISSES and late is not None and int(late.group(1)) > 0 and int(late.group(2)) == 0, misses


def startup_fault(fw_err):
    """Whether the first fault in the firmware's log came at start-up: before the motion started
    (its "mode moving" line) or within STARTUP_S of the firmware's start (its "mode fault at T s"
    line). Returns (bool, what the log says about when)."""
    moving = None
    for line in fw_err.splitlines():
        m = re.match(r"hip-firmware: mode (\w+) at ([\d.]+) s$", line)
        if m and m.group(1) == "moving" and moving is None:
            moving = float(m.group(2))
        if m and m.group(1) == "fault" and float(m.group(2)) < STARTUP_S:
            return True, "in fault mode at %s s, within %.0f s of the start" % (m.group(2), STARTUP_S)
        if line.startswith("hip-firmware: fault "):
            if moving is None:
                return True, "before the motion started"
            return False, "the motion started at %.3f s" % moving
    return False, ""


def attempt(firmware, sim, rt, tmp, n):
    bus = "udp:239.74.164.%d:%d" % (10 + (os.getpid() + n) % 200, 43000 + (os.getpid() + n) % 2000)
    pose, tele = os.path.join(tmp, "pose%d.csv" % n), os.path.join(tmp, "fw%d.csv" % n)
    simp = subprocess.Popen(rt + [sim, "--bus", bus, "--pose-log", pose], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        fw = subprocess.run([firmware, "--bus", bus, "--assume-home-pose", "--auto-enable", "--trajectory", "paper",
                             "--stop-after-trajectory", "--duration", "30", "--telemetry", tele],
                            stderr=subprocess.PIPE, text=True, timeout=45)
        fw_err, fw_rc = fw.stderr, fw.returncode
    except subprocess.TimeoutExpired as e:
        fw_err, fw_rc = (e.stderr or b"").decode() if isinstance(e.stderr, bytes) else (e.stderr or ""), -1
    simp.send_signal(signal.SIGINT)
    try:
        sim_out, sim_err = simp.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        simp.kill()
        sim_out, sim_err = simp.communicate()
    return fw_rc, fw_err, sim_out + sim_err, tele, pose


def main():
    firmware, sim = sys.argv[1], sys.argv[2]
    attempts = int(sys.argv[3]) if len(sys.argv) > 3 else 4
    t_start = time.monotonic()
    lock = subprocess.run([sim, "--lockstep", "--trajectory", "paper", "--json"], capture_output=True, text=True)
    if lock.returncode != 0:
        raise SystemExit("two_process_paper: FAIL: lockstep run: " + lock.stderr.strip())
    ref = json.loads(lock.stdout)
    print("two_process_paper: lockstep: RMS %.4f deg, max %.4f deg" % (ref["rms_error_deg"], ref["max_error_deg"]))
    if os.geteuid() == 0 and not shutil.which("chrt"):
        raise SystemExit("two_process_paper: FAIL: 'chrt' not found (Debian package util-linux)")
    rt = ["chrt", "-f", "70"] if os.geteuid() == 0 else []
    if not rt:
        print("two_process_paper: warning: not root, hip-sim runs without SCHED_FIFO")
    tmp = tempfile.mkdtemp(prefix="two_process_paper.")
    stalls = []
    for n in range(attempts):
        if n > 0 and time.monotonic() - t_start > 40:
            print("two_process_paper: no time left for attempt %d (the test stays under a minute)" % (n + 1))
            break
        fw_rc, fw_err, sim_txt, tele, pose = attempt(firmware, sim, rt, tmp, n)
        print(fw_err.strip())
        print(sim_txt.strip())
        faults = [l for l in fw_err.splitlines() if l.startswith("hip-firmware: fault ")]
        jit = re.search(r"\|period - nominal\| median ([\d.]+) us, p99 ([\d.]+) us, max ([\d.]+) us", fw_err)
        lag = re.search(r"worst lag ([\d.]+) ms", sim_txt)
        stall_ms = max(float(jit.group(3)) / 1000 + PERIOD_MS if jit else 0.0, float(lag.group(1)) if lag else 0.0)
        is_starved, misses = starved(fw_err)
        if faults:
            at_startup, when = startup_fault(fw_err)
            if at_startup and stall_ms <= STALL_MS:
                raise SystemExit("two_process_paper: FAIL: %s at start-up (%s) without a stall of the machine "
                                 "(worst %.1f ms)" % (faults[0], when, stall_ms))
            if stall_ms > STALL_MS or is_starved:
                stalls.append(stall_ms)
                if os.path.exists(tele) and os.path.exists(pose):
                    k, prms, pmx = tracking(tele, pose)
                    if k:
                        print("two_process_paper: attempt %d, before the stall (reported, not asserted): RMS %.4f deg, "
                              "max %.4f deg over %d main-phase samples (lockstep %.4f, %.4f)"
                              % (n + 1, prms, pmx, k, ref["rms_error_deg"], ref["max_error_deg"]))
                why = ("a %.1f ms stall of the machine (over the %.0f ms a supervision tolerates)"
                       % (stall_ms, STALL_MS) if stall_ms > STALL_MS else
                       "the firmware's thread starved of the CPU (%d deadline misses and skipped ticks; TPDOs "
                       "read late though hip-sim answered all in time)" % misses)
                print("two_process_paper: attempt %d: %s%s after %s: the supervision rightly tripped; %s"
                      % (n + 1, faults[0], " at start-up (%s)" % when if at_startup else "", why,
                         "retrying" if n + 1 < attempts else "no attempt left"))
                continue
            raise SystemExit("two_process_paper: FAIL: %s without a stall of the machine (worst %.1f ms)"
                             % (faults[0], stall_ms))
        if fw_rc != 0 or "shutdown: drives disabled" not in fw_err:
            raise SystemExit("two_process_paper: FAIL: hip-firmware exit %d without a confirmed shutdown" % fw_rc)
        samples, rms, mx = tracking(tele, pose)
        missed = [int(m) for m in re.findall(r"(\d+) TPDOs missed", fw_err)]
        print("two_process_paper: two processes: RMS %.4f deg, max %.4f deg over %d main-phase samples "
              "(lockstep RMS %.4f, max %.4f: ratios %.2f, %.2f); TPDOs missed per drive %s; jitter "
              "|period - 1 ms| median %s us, p99 %s us, max %s us"
              % (rms, mx, samples, ref["rms_error_deg"], ref["max_error_deg"], rms / ref["rms_error_deg"],
                 mx / ref["max_error_deg"], missed, jit.group(1) if jit else "?", jit.group(2) if jit else "?",
                 jit.group(3) if jit else "?"))
        if samples < 7900:
            # Ticks the firmware skipped (its thread did not get the CPU in time) shorten the main
            # phase: that attempt measured the machine, not the loop; retried like a stall.
            stalls.append(stall_ms)
            print("two_process_paper: attempt %d: only %d main-phase samples (8 s = 8000): the firmware skipped "
                  "ticks; %s" % (n + 1, samples, "retrying" if n + 1 < attempts else "no attempt left"))
            continue
        met = rms <= BOUND * ref["rms_error_deg"] and mx <= BOUND * ref["max_error_deg"]
        print("two_process_paper: issue 6 target (RMS and max within %gx of lockstep): %s" % (BOUND, "met" if met else "NOT met"))
        if not met:
            if stall_ms > SPOIL_MS or is_starved:
                stalls.append(stall_ms)
                print("two_process_paper: attempt %d: a %.0f ms stall of the machine (over %.0f ms): %s"
                      % (n + 1, stall_ms, SPOIL_MS, "retrying" if n + 1 < attempts else "no attempt left"))
                continue
            raise SystemExit("two_process_paper: FAIL: not within %gx of lockstep without a stall of the machine "
                             "(worst %.1f ms)" % (BOUND, stall_ms))
        shutil.rmtree(tmp, ignore_errors=True)
        print("two_process_paper: OK")
        return 0
    print("two_process_paper: FAIL: every attempt was spoiled by a stall of the machine (%s ms): the two-process "
          "figures were not measured" % ", ".join("%.0f" % s for s in stalls))
    return 1


if __name__ == "__main__":
    sys.exit(main())
