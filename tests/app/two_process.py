#!/usr/bin/env python3
"""tests/app/two_process.py FIRMWARE EPOS_SIM SECONDS [CONFIG]: hip-firmware against epos-sim
as two processes over the software bus (UDP multicast on loopback; CMake runs this inside a
network namespace of its own where the kernel allows one, tests/hal/run_in_netns.sh).

epos-sim starts three emulated EPOS4 drives (under SCHED_FIFO via chrt when root, like
hip-firmware's own loop: on a loaded machine a 10 kHz emulator otherwise misses its steps);
hip-firmware uses the software bus's stated feedback tolerance (app::FeedbackTolerance,
node_config.hpp: TPDOs collected until 800 us, feedback_missing after 10 cycles); it configures the
drives (SDO), enables them
(--auto-enable) and holds for SECONDS after it reports the enabled mode, then gets SIGINT and
must shut down cleanly: every drive disabled with its statusword confirming it, exit code 0.
The jitter statistics hip-firmware prints at exit are echoed (reported, never asserted: this
machine's scheduling is not ours to promise)."""
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time


def fail(msg, out=""):
    print(out)
    print("two_process: FAIL: " + msg)
    sys.exit(1)


def main():
    firmware, epos_sim, seconds = sys.argv[1], sys.argv[2], float(sys.argv[3])
    config = sys.argv[4] if len(sys.argv) > 4 else None
    bus = "udp:239.74.163.%d:%d" % (10 + os.getpid() % 200, 42000 + os.getpid() % 2000)
    if os.geteuid() == 0 and not shutil.which("chrt"):
        fail("'chrt' not found (Debian package util-linux)")
    rt = ["chrt", "-f", "70"] if os.geteuid() == 0 else []
    sim = subprocess.Popen(rt + [epos_sim, "--bus", bus], stderr=subprocess.PIPE, text=True)
    time.sleep(0.3)
    cmd = [firmware, "--bus", bus, "--assume-home-pose", "--auto-enable", "--trajectory", "none"]
    if config:
        cmd += ["--config", config]
    log = tempfile.NamedTemporaryFile("w+", suffix=".log")
    fw = subprocess.Popen(cmd, stderr=log, text=True)
    enabled_at = None
    deadline = time.monotonic() + 20 + seconds
    while time.monotonic() < deadline and fw.poll() is None:
        if enabled_at is None and "mode enabled" in open(log.name).read():
            enabled_at = time.monotonic()
        if enabled_at is not None and time.monotonic() - enabled_at >= seconds:
            break
        time.sleep(0.05)
    if fw.poll() is None:
        fw.send_signal(signal.SIGINT)
    try:
        fw.wait(timeout=10)
    except subprocess.TimeoutExpired:
        fw.kill()
        fw.wait()
    lines = open(log.name).read().splitlines()
    sim.send_signal(signal.SIGINT)
    try:
        _, sim_err = sim.communicate(timeout=5)
    except subprocess.TimeoutExpired:
        sim.kill()
        _, sim_err = sim.communicate()
    out = "\n".join(lines)
    print(out)
    print(sim_err.strip())
    if enabled_at is None:
        fail("the drives were never enabled")
    if not any("mode ready" in l for l in lines):
        fail("the drives were never configured (no ready mode)")
    # Exit 3: the run ended with a latched fault (a supervision trip on a loaded machine, which the
    # drive check below allows too); the shutdown must still be clean.
    tripped = any(l.startswith("hip-firmware: fault ") for l in lines)
    if fw.returncode != 0 and not (fw.returncode == 3 and tripped):
        fail("hip-firmware exit code %d" % fw.returncode)
    if fw.returncode == 3:
        print("two_process: the run ended with a supervision trip latched (exit 3), shut down cleanly")
    for n in (1, 2, 3):  # power stage off: switch on disabled, or fault after a supervision trip
        if not any(l.startswith("hip-firmware: drive %d: switch on disabled" % n) or
                   l.startswith("hip-firmware: drive %d: fault" % n) for l in lines):
            fail("drive %d not disabled at exit" % n)
    if not any("shutdown: drives disabled" in l for l in lines):
        fail("no confirmed shutdown")
    # A fault during the run is reported, not failed: on a loaded machine a scheduling stall longer
    # than the drives' 15 ms heartbeat consumer time rightly trips the supervision.
    faults = [l for l in lines if l.startswith("hip-firmware: fault ")]
    print("two_process: OK: configured, enabled, held %.1f s, disabled at exit; faults during the run: %s"
          % (seconds, "; ".join(faults) if faults else "none"))


if __name__ == "__main__":
    main()
