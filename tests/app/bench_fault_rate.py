#!/usr/bin/env python3
"""tests/app/bench_fault_rate.py FIRMWARE HIP_SIM HIPCTL PARAMS [--seconds S] [--cells LIST] [--json]:
how many faults the controller raises by itself per hour on this machine, for hip-firmware and
hip-sim as two processes over the software bus (run inside tests/hal/run_in_netns.sh).

A cell is one combination of
  motion  idle (enabled, holding the home pose) | moving (`hipctl run paper` over and over)
  load    none | stress (`stress-ng --cpu 2` beside: two busy workers on the 2-core machine)
  sched   fifo (both processes under SCHED_FIFO: hip-sim via chrt -f 70, hip-firmware's own
          loop at 80) | normal (the capability to raise it dropped with setpriv: best effort)
Each cell runs S seconds (default 60) after the first enable. A fault episode is a `mode fault`
line in hip-firmware's log; the bench then resets and enables again (a command the user would
give) and counts on; the mode is read from hip-firmware's log, so that the bench itself starts
processes only to recover and to start motions. Printed: episodes, faults per hour, and the first fault of each episode by
name. A benchmark, not a test: nothing is asserted about the rates (the machine's load is not
ours); a cell whose controller does not even become enabled within 30 s says so and the bench
goes on.
SCHED_FIFO needs root (CAP_SYS_NICE); as another user every cell runs best effort and says so.
--cells: comma-separated MOTION-LOAD-SCHED names (idle-stress-fifo, ...); default all eight."""
import argparse
import itertools
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time


def die(msg):
    print("bench_fault_rate: FAIL: " + msg)
    sys.exit(1)


class Cell:
    def __init__(self, args, motion, load, sched, bus):
        self.a, self.motion, self.load, self.sched, self.bus = args, motion, load, sched, bus
        self.procs = []
        self.tmp = tempfile.mkdtemp(prefix="bench_fault_rate_")
        self.fw_log = os.path.join(self.tmp, "fw.log")

    def name(self):
        return "%s-%s-%s" % (self.motion, self.load, self.sched)

    def prefix(self, prio):
        if self.sched == "fifo":
            return ["chrt", "-f", str(prio)] if os.geteuid() == 0 else []
        return ["setpriv", "--bounding-set=-sys_nice"] if os.geteuid() == 0 else []

    def hipctl(self, *argv, timeout=15):
        try:
            return subprocess.run([self.a.hipctl] + list(argv) + ["--bus", self.bus], capture_output=True,
                                  text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            return None

    def mode(self):
        """The controller's mode from hip-firmware's own log (its `mode X at T s` lines): watching
        it starts no process (on this VM a process started every 0.2 s stalls the real-time
        threads by itself, which is what the bench would then measure)."""
        modes = re.findall(r"^hip-firmware: mode (\w+) at", self.log(), re.M)
        return modes[-1] if modes else None

    def log(self):
        with open(self.fw_log) as f:
            return f.read()

    def episodes(self):
        return self.log().count("hip-firmware: mode fault")

    def bring_back(self, deadline):
        """Reset until ready, then enable; True once enabled."""
        while time.monotonic() < deadline:
            m = self.mode()
            if m == "fault":
                self.hipctl("reset")
            elif m == "ready":
                self.hipctl("enable")
            elif m in ("enabled", "moving"):
                return True
            time.sleep(0.2)
        return False

    def run(self):
        if self.load == "stress":
            self.procs.append(subprocess.Popen(["stress-ng", "--cpu", "2", "--quiet"], stdout=subprocess.DEVNULL,
                                               stderr=subprocess.DEVNULL))
        sim = subprocess.Popen(self.prefix(70) + [self.a.sim, "--bus", self.bus, "--params", self.a.params],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        self.procs.append(sim)
        time.sleep(0.3)
        fw = subprocess.Popen(self.prefix(80) + [self.a.firmware, "--bus", self.bus, "--assume-home-pose", "--config", self.a.params],
                              stdout=subprocess.DEVNULL, stderr=open(self.fw_log, "w"))
        self.procs.append(fw)
        if not self.bring_back(time.monotonic() + 30):
            # A result, not a bench failure: under this load the start-up itself does not finish.
            log = self.log()
            self.stop()
            return {"cell": self.name(), "seconds": 0, "episodes": None, "faults_per_hour": None,
                    "first_faults": {}, "firmware_best_effort": "running best effort" in log,
                    "not_enabled_in_30_s": True, "last_mode": (re.findall(r"mode (\w+) at", log) or ["none"])[-1]}
        base = self.episodes()
        t0 = time.monotonic()
        end = t0 + self.a.seconds
        mover = None
        while time.monotonic() < end:
            if self.motion == "moving" and (mover is None or mover.poll() is not None):
                if self.mode() == "enabled":
                    mover = subprocess.Popen([self.a.hipctl, "run", "paper", "--bus", self.bus],
                                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            if self.mode() == "fault":
                if mover is not None and mover.poll() is None:
                    mover.wait(timeout=30)
                self.bring_back(time.monotonic() + 20)
            time.sleep(0.2)
        elapsed = time.monotonic() - t0
        if mover is not None and mover.poll() is None:
            mover.send_signal(signal.SIGINT)
            try:
                mover.wait(timeout=10)
            except subprocess.TimeoutExpired:
                mover.kill()
        log = self.log()
        firsts = re.findall(r"^hip-firmware: fault (\w+)", log, re.M)
        n = self.episodes() - base
        best_effort = "running best effort" in log
        self.stop()
        names = {}
        for f in firsts[-n:] if n > 0 else []:
            names[f] = names.get(f, 0) + 1
        return {"cell": self.name(), "seconds": round(elapsed, 1), "episodes": n,
                "faults_per_hour": round(n * 3600.0 / elapsed, 1), "first_faults": names,
                "firmware_best_effort": best_effort}

    def stop(self):
        for p in reversed(self.procs):
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
                try:
                    p.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()
        shutil.rmtree(self.tmp, ignore_errors=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("firmware")
    ap.add_argument("sim")
    ap.add_argument("hipctl")
    ap.add_argument("params")
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--cells", default="")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    if not (a.seconds > 0 and a.seconds < 1e6):
        print("bench_fault_rate: error: --seconds %s: expected 0 < S < 1e6" % a.seconds)
        sys.exit(2)
    all_cells = ["%s-%s-%s" % c for c in itertools.product(("idle", "moving"), ("none", "stress"), ("fifo", "normal"))]
    cells = a.cells.split(",") if a.cells else all_cells
    for c in cells:
        if c not in all_cells:
            print("bench_fault_rate: error: --cells: unknown cell '%s' (known: %s)" % (c, ", ".join(all_cells)))
            sys.exit(2)
    for tool in ("stress-ng", "chrt", "setpriv"):
        if not shutil.which(tool):
            die("'%s' not found (Debian package %s)" % (tool, "stress-ng" if tool == "stress-ng" else "util-linux"))
    # Private copies: a rebuild during a long bench must not swap the binaries under it.
    bindir = tempfile.mkdtemp(prefix="bench_fault_rate_bin_")
    for attr in ("firmware", "sim", "hipctl"):
        dst = os.path.join(bindir, os.path.basename(getattr(a, attr)))
        shutil.copy2(getattr(a, attr), dst)
        setattr(a, attr, dst)
    rows = []
    for k, c in enumerate(cells):
        motion, load, sched = c.split("-")
        bus = "udp:239.74.163.%d:%d" % (10 + (os.getpid() + k) % 200, 42000 + (os.getpid() + k) % 2000)
        rows.append(Cell(a, motion, load, sched, bus).run())
        if not a.json:
            r = rows[-1]
            if r["episodes"] is None:
                print("%-22s never enabled within 30 s (last mode %s)%s" % (
                    r["cell"], r["last_mode"], "  (firmware best effort)" if r["firmware_best_effort"] else ""), flush=True)
                continue
            print("%-22s %6.0f s  %3d episodes  %8.1f faults/h  %s%s" % (
                r["cell"], r["seconds"], r["episodes"], r["faults_per_hour"],
                ", ".join("%s x%d" % kv for kv in sorted(r["first_faults"].items())) or "-",
                "  (firmware best effort)" if r["firmware_best_effort"] else ""), flush=True)
    shutil.rmtree(bindir, ignore_errors=True)
    with open("/proc/loadavg") as f:
        load = f.read().split()[0]
    if a.json:
        print(json.dumps({"load_average_at_end": float(load), "cells": rows}))
    else:
        print("load average at the end: %s (other work on the machine included)" % load)


if __name__ == "__main__":
    main()
