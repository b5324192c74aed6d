#!/usr/bin/env python3
"""tests/runner/two_process_master_loss.py HIP_FIRMWARE HIP_SIM KILL|STOP SILENT_S [PARAMS.toml]:
the master lost mid-motion with hip-firmware and hip-sim as two processes over the software bus
(UDP multicast on loopback; CMake runs this in a network namespace of its own,
tests/hal/run_in_netns.sh).

1. `hip-sim --bus BUS --pose-log P` emulates the drives and the plant and logs the true pose at
   every SYNC (realtime_sim.hpp). `hip-firmware --auto-enable --trajectory paper` runs the paper
   trajectory; MOVE_S after it reports the moving mode it gets SIGKILL (KILL) or SIGSTOP (STOP:
   frozen, then killed at the end of the silence).
2. For SILENT_S no master runs. The drives' heartbeat consumers (1016) time out and their
   abort-connection reaction (6007 = 3, with 605A = 6: the quick-stop ramp, then Quick stop
   active) holds the joint on the drives' own loops (drive_config.hpp).
3. A second `hip-firmware --auto-enable --trajectory none` takes the held drives over and enables
   them (transition 16); HOLD_S after it reports the enabled mode it is killed as well, and
   hip-sim is stopped.

The pose log's rows taken at SYNC arrivals (at_sync 1) stop while no master sends SYNCs, which
marks the silence exactly (hip-sim goes on logging on the plant's clock with at_sync 0, which gives
the swing during the silence): the last SYNC row before the gap is the pose when the master went
silent, the first SYNC row after the gap the pose
the drives held it at (SILENT_S later), the rows after that the take-over and enable.
Asserted, from the mechanism rather than from timing: the rest pose within REST_LIMIT_DEG (2 deg)
of the pose at the silence; the largest excursion from the held pose during the take-over within
TAKEOVER_LIMIT_DEG; the new firmware reached the enabled mode. The figures are printed.
A machine stall does not change what is asserted: the drives hold on their own whatever the
master does, and a late master only lengthens the silence.
"""
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from two_process_paper import angle_between  # noqa: E402  (the orientation error, paper eq. 4)

MOVE_S = 1.0  # into the trajectory when the master is lost
HOLD_S = 2.0  # the new firmware holds this long after it is enabled
# The rest pose within 2 deg (the goal) of the pose at the silence. The mechanism: after the last
# SYNC the joint coasts on the last torque until the drives' consumer time (1016, 15 ms after the
# last heartbeat, which comes from the same cycle as the SYNC) runs out, at the paper trajectory's
# ~62 deg/s 1 s in: at most 0.93 deg; then the quick-stop ramp and the drives' load-tuned hold
# settle, a part that grows on a loaded machine (hip-sim behind real time, the drives' loop ticks
# late). HIP_MASTER_LOSS_REST_LIMIT_DEG overrides it.
REST_LIMIT_DEG = float(os.environ.get("HIP_MASTER_LOSS_REST_LIMIT_DEG", 2.0))
# The take-over: the drives hold zero speed by themselves until the enable, then the controller's
# gravity torque at the measured pose takes over (controller.hpp: resume). Lockstep's figures
# (tests/baselines/master_kill_*_takeover_deg.txt) are well under it; a dropped joint falls
# degrees within a tenth of a second.
TAKEOVER_LIMIT_DEG = 0.5
GAP_NS = 100_000_000  # a gap in the pose log longer than this is the silence


def fail(msg):
    print("two_process_master_loss: FAIL: " + msg)
    sys.exit(1)


def angle_deg(qa, qb):
    return math.degrees(angle_between(qa, qb))


def wait_for(log, text, timeout, proc):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if text in open(log).read():
            return True
        if proc.poll() is not None:
            return False
        time.sleep(0.02)
    return False


def stop(proc, sig):
    if proc.poll() is None:
        proc.send_signal(sig)
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def main():
    firmware, hip_sim, how, silent_s = sys.argv[1], sys.argv[2], sys.argv[3], float(sys.argv[4])
    params = sys.argv[5] if len(sys.argv) > 5 else None
    if how not in ("KILL", "STOP"):
        fail("the third argument must be KILL or STOP")
    bus = "udp:239.74.164.%d:%d" % (10 + os.getpid() % 200, 44000 + os.getpid() % 2000)
    if os.geteuid() == 0 and not shutil.which("chrt"):
        fail("'chrt' not found (Debian package util-linux)")
    rt = ["chrt", "-f", "70"] if os.geteuid() == 0 else []
    tmp = tempfile.mkdtemp(prefix="master_loss_")
    pose_log = os.path.join(tmp, "pose.csv")
    cfg = ["--config", params] if params else []
    sim_cmd = rt + [hip_sim, "--bus", bus, "--pose-log", pose_log] + (["--params", params] if params else [])
    sim = subprocess.Popen(sim_cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    time.sleep(0.3)
    log1, log2 = os.path.join(tmp, "fw1.log"), os.path.join(tmp, "fw2.log")
    fw1 = subprocess.Popen([firmware, "--bus", bus, "--assume-home-pose", "--auto-enable", "--trajectory", "paper"] + cfg,
                           stderr=open(log1, "w"), text=True)
    moving = wait_for(log1, "mode moving", 30, fw1)
    fw2 = None
    enabled2 = False
    try:
        if not moving:
            fail("the first firmware never reached the moving mode:\n" + open(log1).read())
        time.sleep(MOVE_S)
        fw1.send_signal(signal.SIGKILL if how == "KILL" else signal.SIGSTOP)
        time.sleep(silent_s)
        fw1.kill()  # a stopped process is killed too: the new firmware replaces it
        fw1.wait()
        fw2 = subprocess.Popen([firmware, "--bus", bus, "--assume-home-pose", "--auto-enable", "--trajectory", "none"] + cfg,
                               stderr=open(log2, "w"), text=True)
        enabled2 = wait_for(log2, "mode enabled", 30, fw2)
        if enabled2:
            time.sleep(HOLD_S)
    finally:
        if fw2 is not None:
            stop(fw2, signal.SIGKILL)
        if fw1.poll() is None:
            fw1.kill()
            fw1.wait()
        stop(sim, signal.SIGINT)
    sim_out = sim.stdout.read()
    print("--- first firmware (lost after %.1f s of motion by SIG%s)" % (MOVE_S, how))
    print(open(log1).read().strip())
    print("--- second firmware")
    print(open(log2).read().strip() if os.path.exists(log2) else "(not started)")
    print("--- hip-sim")
    print(sim_out.strip())
    if not enabled2:
        fail("the second firmware never enabled the held drives")
    rows, silent_rows = [], []  # at SYNC arrivals; on the plant's clock without SYNCs
    with open(pose_log) as f:
        f.readline()
        for line in f:
            p = line.strip().split(",")
            if len(p) < 4:
                continue
            row = (int(p[0]), [float(v) for v in p[1:4]])
            (rows if len(p) < 5 or p[4] == "1" else silent_rows).append(row)
    gaps = [k for k in range(1, len(rows)) if rows[k][0] - rows[k - 1][0] > GAP_NS]
    if not gaps:
        fail("no silence in the pose log (%d rows)" % len(rows))
    k = max(gaps, key=lambda j: rows[j][0] - rows[j - 1][0])
    silence_s = (rows[k][0] - rows[k - 1][0]) * 1e-9
    q_silent, q_rest = rows[k - 1][1], rows[k][1]
    rest = angle_deg(q_silent, q_rest)
    takeover = max(angle_deg(q_rest, q) for _, q in rows[k:])
    swing = max([angle_deg(q_silent, q) for t, q in silent_rows if rows[k - 1][0] < t < rows[k][0]] or [rest])
    print("two_process_master_loss: largest excursion during the silence %.4f deg (%d rows on the "
          "plant's clock)" % (swing, len(silent_rows)))
    print("two_process_master_loss: SIG%s %.1f s into the motion; no SYNC for %.3f s; rest %.4f deg from "
          "the pose at the silence (limit %.1f); take-over: largest excursion %.4f deg over %d SYNCs "
          "(limit %.1f)" % (how, MOVE_S, silence_s, rest, REST_LIMIT_DEG, takeover, len(rows) - k,
                            TAKEOVER_LIMIT_DEG))
    if silence_s < 0.5 * silent_s:
        fail("the silence in the pose log (%.3f s) is shorter than the one made (%.1f s)" % (silence_s, silent_s))
    if rest > REST_LIMIT_DEG:
        fail("the joint came to rest %.3f deg from where the master left it" % rest)
    if takeover > TAKEOVER_LIMIT_DEG:
        fail("the take-over moved the held joint %.3f deg" % takeover)
    print("two_process_master_loss: ok")


if __name__ == "__main__":
    main()
