#!/usr/bin/env python3
"""tests/runner/lockstep_kill_logs.py HIP_SIM: a lockstep run killed (SIGKILL) mid-run leaves its
logs on disk (sim/runner/lockstep_log_streams.hpp).

1. `hip-sim --lockstep --out FULL` runs to the end: the reference logs (the lockstep run is
   deterministic, so a killed run's logs must be a prefix of these, byte for byte).
2. `hip-sim --lockstep --out KILLED` is watched: once its closed_loop.csv on disk reaches
   KILL_AT_S of virtual time it gets SIGKILL at once.
Asserted: closed_loop.csv and closed_loop_bus.log of the killed run end on a whole line, are byte
prefixes of the full run's, still hold everything seen on disk before the kill, and reach the
same virtual time within MAX_APART_S of each other (each is flushed at least every 50 ms of virtual
time; the exact bound against the runner's clock is test_lockstep_log_streams.cpp's). Before
the logs streamed, a killed run left no log at all."""
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

KILL_AT_S = 2.0      # virtual time on disk at which the run is killed
MAX_APART_S = 0.1    # the 100 ms a kill may lose
BUS_EPOCH_S = 1.0    # LockstepRunner::kBusLogEpoch


def fail(msg):
    print("lockstep_kill_logs: FAIL: " + msg)
    sys.exit(1)


def read(path):
    with open(path, "rb") as f:
        return f.read()


def last_t_csv(data):
    lines = data.split(b"\n")
    return float(lines[-2].split(b",")[0]) if len(lines) > 2 else -1.0


def last_t_bus(data):
    lines = data.split(b"\n")
    return float(lines[-2].split(b")")[0][1:]) - BUS_EPOCH_S if len(lines) > 1 and lines[-2] else -1.0


def main():
    sim = sys.argv[1]
    tmp = tempfile.mkdtemp(prefix="lockstep_kill_logs_")
    full, killed = os.path.join(tmp, "full"), os.path.join(tmp, "killed")
    t0 = time.monotonic()
    r = subprocess.run([sim, "--lockstep", "--out", full, "--json"], capture_output=True, text=True, timeout=300)
    if r.returncode != 0:
        fail("the full run: exit %d: %s" % (r.returncode, r.stderr.strip()))
    print("lockstep_kill_logs: the full run took %.1f s" % (time.monotonic() - t0))
    csv_full = read(os.path.join(full, "closed_loop.csv"))
    bus_full = read(os.path.join(full, "closed_loop_bus.log"))

    p = subprocess.Popen([sim, "--lockstep", "--out", killed], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    csv_path, bus_path = os.path.join(killed, "closed_loop.csv"), os.path.join(killed, "closed_loop_bus.log")
    seen = -1.0
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and p.poll() is None:
        if os.path.exists(csv_path):
            seen = last_t_csv(read(csv_path))
            if seen >= KILL_AT_S:
                break
        time.sleep(0.005)
    if p.poll() is not None:
        fail("the run ended (exit %s) before its log reached %.1f s on disk (last %.3f s)" % (p.returncode, KILL_AT_S, seen))
    p.send_signal(signal.SIGKILL)
    p.wait()
    csv_k, bus_k = read(csv_path), read(bus_path)
    t_csv, t_bus = last_t_csv(csv_k), last_t_bus(bus_k)
    print("lockstep_kill_logs: killed with %.3f s of virtual time seen on disk; the logs left hold %.3f s (CSV, %d "
          "bytes of %d), %.3f s (bus log, %d bytes of %d)" % (seen, t_csv, len(csv_k), len(csv_full), t_bus,
                                                                len(bus_k), len(bus_full)))
    for name, k, f in (("closed_loop.csv", csv_k, csv_full), ("closed_loop_bus.log", bus_k, bus_full)):
        if not k.endswith(b"\n"):
            fail("%s ends inside a line" % name)
        if not f.startswith(k):
            fail("%s is not a prefix of the full run's" % name)
        if len(k) >= len(f):
            fail("%s is the whole log: the kill came after the run" % name)
    if t_csv < seen:
        fail("the CSV lost rows it had on disk before the kill (%.3f < %.3f s)" % (t_csv, seen))
    if abs(t_csv - t_bus) > MAX_APART_S:
        fail("the two logs end %.3f s apart (more than %.1f s)" % (abs(t_csv - t_bus), MAX_APART_S))
    shutil.rmtree(tmp, ignore_errors=True)
    print("lockstep_kill_logs: ok")


if __name__ == "__main__":
    main()
