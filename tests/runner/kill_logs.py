#!/usr/bin/env python3
"""tests/runner/kill_logs.py HIP_FIRMWARE HIP_SIM: no log is lost when a process is killed.

hip-sim (drives and plant in real time, with --out and --pose-log) and hip-firmware (--telemetry,
the paper trajectory) run as two processes over the software bus (CMake runs this inside a
network namespace of its own, tests/hal/run_in_netns.sh). Mid-trajectory the firmware gets
SIGKILL; half a second later hip-sim does too. Neither writes anything at exit, so what is on disk
is what they streamed (hal/linux/line_log.hpp: whole lines, flushed at least every 50 ms):
  - the firmware's CSV ends on a whole line, and its last row's t_mono_ns is within 100 ms of the
    firmware's kill;
  - hip-sim's pose log goes on after the master is gone (rows on the plant's clock, at_sync 0,
    up to the end), ends on a whole line, its last row within 100 ms of hip-sim's kill;
  - hip-sim's bus.log (candump log, wall-clock stamps) and telemetry.csv (t from hip-sim's start,
    which the pose log's first row, 1.5 ms after the start, fixes) end likewise.
Every bound is 100 ms plus SCHEDULING_MARGIN_S: the processes run under SCHED_FIFO (as root), but
the kill itself and the reading of the clock here are not instantaneous on a loaded machine.
"""
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time

LOSS_S = 0.100               # what a killed process may lose: its last 100 ms (hal/linux/line_log.hpp)
SCHEDULING_MARGIN_S = 0.050  # the kill and this script's clock reading, on a loaded machine
LIMIT_S = LOSS_S + SCHEDULING_MARGIN_S
POSE_START_OFFSET_S = 0.0015  # the pose log's first row: 1.5 ms without a SYNC after the start


def fail(msg):
    print("kill_logs: FAIL: " + msg)
    sys.exit(1)


def whole_lines(path, what):
    if not os.path.exists(path):
        fail("%s: %s was not written" % (what, path))
    data = open(path, "rb").read()
    if not data:
        fail("%s: %s is empty" % (what, path))
    if not data.endswith(b"\n"):
        fail("%s: %s ends inside a line: %r" % (what, path, data[-80:]))
    return data.decode().splitlines()


def within(what, t_last, t_kill):
    lag = t_kill - t_last
    print("kill_logs: %s: last entry %.1f ms before the kill (limit %.0f ms)" % (what, lag * 1e3, LIMIT_S * 1e3))
    if lag > LIMIT_S:
        fail("%s: the last %.1f ms before the kill are lost (limit %.0f ms)" % (what, lag * 1e3, LIMIT_S * 1e3))
    if lag < -SCHEDULING_MARGIN_S:
        fail("%s: an entry %.1f ms after the kill" % (what, -lag * 1e3))


def main():
    firmware, sim = sys.argv[1], sys.argv[2]
    if os.geteuid() == 0 and not shutil.which("chrt"):
        fail("'chrt' not found (Debian package util-linux)")
    rt = ["chrt", "-f", "70"] if os.geteuid() == 0 else []
    bus = "udp:239.74.165.%d:%d" % (10 + os.getpid() % 200, 44000 + os.getpid() % 2000)
    tmp = tempfile.mkdtemp(prefix="kill_logs.")
    out, pose, fw_csv = os.path.join(tmp, "sim"), os.path.join(tmp, "pose.csv"), os.path.join(tmp, "fw.csv")
    fw_log = open(os.path.join(tmp, "fw.log"), "w+")
    simp = subprocess.Popen(rt + [sim, "--bus", bus, "--out", out, "--pose-log", pose],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(0.3)
    fw = subprocess.Popen([firmware, "--bus", bus, "--assume-home-pose", "--auto-enable", "--trajectory", "paper", "--duration", "30",
                           "--telemetry", fw_csv], stderr=fw_log)
    try:
        deadline = time.monotonic() + 20
        while "mode moving" not in open(fw_log.name).read():
            if fw.poll() is not None or simp.poll() is not None or time.monotonic() > deadline:
                fail("the trajectory did not start: " + open(fw_log.name).read().strip().replace("\n", " | "))
            time.sleep(0.05)
        # A random phase: the firmware writes its CSV every 20 ms, and the line this waited for was
        # written at one of those instants; a fixed delay would always kill just after a write.
        time.sleep(1.0 + random.uniform(0.0, LOSS_S))
        t_fw_kill = time.monotonic()
        fw.kill()
        fw.wait()
        time.sleep(0.5)
        t_sim_kill, t_sim_kill_wall = time.monotonic(), time.time()
        simp.kill()
        simp.wait()
    finally:
        for p in (fw, simp):
            if p.poll() is None:
                p.kill()
                p.wait()

    rows = whole_lines(fw_csv, "hip-firmware --telemetry")
    col = rows[0].split(",").index("t_mono_ns")
    within("hip-firmware --telemetry", int(rows[-1].split(",")[col]) * 1e-9, t_fw_kill)

    poses = whole_lines(pose, "hip-sim --pose-log")
    if poses[0] != "t_mono_ns,q1,q2,q3,at_sync":
        fail("hip-sim --pose-log: header %r" % poses[0])
    p = [r.split(",") for r in poses[1:]]
    within("hip-sim --pose-log", int(p[-1][0]) * 1e-9, t_sim_kill)
    after = [r for r in p if int(r[0]) * 1e-9 > t_fw_kill + LIMIT_S]
    if not after or any(r[4] != "0" for r in after):
        fail("hip-sim --pose-log: no rows on the plant's clock once the master was gone")
    span = (int(after[-1][0]) - int(after[0][0])) * 1e-9
    print("kill_logs: hip-sim --pose-log: %d rows on the plant's clock over the %.0f ms without a master"
          % (len(after), span * 1e3))
    if len(after) < 0.5 * span / 0.0015:
        fail("hip-sim --pose-log: %d rows in %.0f ms without a master (one per 1.5 ms expected)"
             % (len(after), span * 1e3))

    bus_log = whole_lines(os.path.join(out, "bus.log"), "hip-sim bus.log")
    within("hip-sim bus.log", float(bus_log[-1].split(")")[0].lstrip("(")), t_sim_kill_wall)

    tele = whole_lines(os.path.join(out, "telemetry.csv"), "hip-sim telemetry.csv")
    start = int(p[0][0]) * 1e-9 - POSE_START_OFFSET_S
    within("hip-sim telemetry.csv", start + float(tele[-1].split(",")[0]), t_sim_kill)
    shutil.rmtree(tmp, ignore_errors=True)
    print("kill_logs: ok")


if __name__ == "__main__":
    main()
