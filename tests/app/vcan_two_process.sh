#!/bin/busybox sh
# tests/app/vcan_two_process.sh: the guest side of app.two_process_vcan (the two processes against vcan):
# runs inside scripts/vcan-vm/run-vm.sh (Debian's kernel, busybox, vcan0) with hip-firmware-static
# and /usr/bin/hip-sim (dynamic, with its libraries: tests/app/run_vcan_two_process.sh).
#
# hip-sim emulates the three EPOS4 drives and the Simbody plant of the mechanism; hip-firmware
# configures the drives over SDO, enables them (--auto-enable), runs the paper trajectory (eq. 36
# after its minimum-jerk approach, then the stop segment) and holds; once the motion is done it
# gets SIGINT and must disable the drives. The VM runs with guest time from the instruction count
# (run-vm.sh --icount: the host's load is invisible to the guest, whose CPU is a steady 1
# instruction per ns), so hip-firmware keeps the CAN feedback tolerance of a socketcan bus (TPDOs
# by 500 us, 3 cycles; node_config.hpp).
#
# Asserted: configured (mode ready), enabled, moving, back to enabled after the motion, no fault
# latched, the final pose reached (|q_desired - q| per axis within TOL_DEG at the end, for the
# true pose from hip-sim's pose log and for the firmware's estimate in its telemetry CSV), every
# drive "switch on disabled" at exit, the shutdown confirmed, exit code 0.
# Reported only (emulated time is noisy): tracking error during the motion, jitter, deadline
# misses, TPDOs missed, feedback timing, bus counters.
TOL_DEG=0.25  # the final pose, per axis of q (one encoder count is 0.088 deg at the motor)
WAIT_S=120   # guest seconds for configure + enable + motion; the run takes ~12 s when it goes well

# On a failure: the telemetry of the 30 cycles before the first fault (or the last 30).
telemetry_tail() {
  [ -f /tmp/telemetry.csv ] || return 0
  echo "vcan_two_process: telemetry before the failure (t_s, mode, phase, theta_d1..3, theta1..3, tau1..3, deadline_misses):"
  awk -F, 'NR > 1 { r[NR % 30] = $2 " " $3 " " $4 " " $13 " " $14 " " $15 " " $16 " " $17 " " $18 " " $19 " " $20 " " $21 " " $27; n = NR }
           NR > 1 && $3 == "fault" { exit } END { for (i = n + 1; i <= n + 30; ++i) if ((i % 30) in r) print r[i % 30] }' /tmp/telemetry.csv
}
fail() { echo "vcan_two_process: FAIL: $*"; telemetry_tail; exit 1; }

# util-linux chrt and taskset (dynamic; copied in with libc): hip-sim's 10 kHz loop under
# SCHED_FIFO 70 (on guest CPU 1 when there are two), hip-firmware (its own loop SCHED_FIFO 80).
rt_sim=""; rt_fw=""
if [ -x /usr/bin/chrt ] && [ -x /usr/bin/taskset ]; then
  rt_sim="/usr/bin/chrt -f 70"
  if [ "$(grep -c ^processor /proc/cpuinfo)" -ge 2 ]; then
    rt_sim="/usr/bin/taskset -c 1 $rt_sim"; rt_fw="/usr/bin/taskset -c 0"
  fi
fi
$rt_sim /usr/bin/hip-sim --bus socketcan:vcan0 --pose-log /tmp/pose.csv >/tmp/sim.log 2>&1 &
sim=$!
sleep 0.5
kill -0 $sim 2>/dev/null || { cat /tmp/sim.log; fail "hip-sim did not start"; }

: > /tmp/fw.log
$rt_fw hip-firmware-static --bus socketcan:vcan0 --assume-home-pose --duration $WAIT_S --auto-enable --trajectory paper \
  --telemetry /tmp/telemetry.csv 2>/tmp/fw.log &
fw=$!
t=0
# The motion is over once the core left the moving mode (back to enabled), or a fault ended the
# session; --duration is the backstop (a clean shutdown after WAIT_S s).
while [ $t -lt $((WAIT_S * 4)) ] && kill -0 $fw 2>/dev/null; do
  if grep -q "mode fault" /tmp/fw.log ||
     awk '/mode moving/ { m = 1 } m && /mode enabled/ { d = 1 } END { exit !d }' /tmp/fw.log; then
    break
  fi
  sleep 0.25
  t=$((t + 1))
done
sleep 0.5   # a short hold at the final pose before the stop
kill -INT $fw 2>/dev/null
wait $fw
fw_rc=$?
kill -INT $sim 2>/dev/null
wait $sim

cat /tmp/fw.log
cat /tmp/sim.log
log=/tmp/fw.log
grep -q "mode ready" $log || fail "the drives were never configured (no ready mode)"
grep -q "mode enabled" $log || fail "the drives were never enabled"
grep -q "mode moving" $log || fail "the trajectory never started (no moving mode)"
if grep -q "^hip-firmware: fault " $log; then fail "a fault was latched: $(grep '^hip-firmware: fault ' $log)"; fi
awk '/mode moving/ { m = 1 } m && /mode enabled/ { d = 1 } END { exit !d }' $log ||
  fail "the motion did not finish within ${WAIT_S} s (no enabled mode after moving)"
[ $fw_rc -eq 0 ] || fail "hip-firmware exit code $fw_rc"
for n in 1 2 3; do
  grep -q "^hip-firmware: drive $n: switch on disabled" $log || fail "drive $n not disabled at exit"
done
grep -q "shutdown: drives disabled" $log || fail "no confirmed shutdown"

# Telemetry columns (main.cpp write_csv): 3 mode, 4 phase, 7..9 q_d, 10..12 q (the firmware's
# estimate from the encoders), 28 t_mono_ns (the step, 500 us after the cycle's SYNC was sent).
# Phase 2 = eq. 36 (main), 4 = done. The last record whose phase is done is the reached pose; the
# TRUE pose there is hip-sim's pose log (t_mono_ns,q1,q2,q3 at every SYNC's arrival, same guest
# clock): the first row at or after the cycle's SYNC. (busybox awk has no sqrt: Newton's iteration.)
[ -s /tmp/pose.csv ] || fail "hip-sim wrote no pose log"
awk -F, -v tol="$TOL_DEG" '
  function root(x,  r, i) { if (x <= 0) return 0; r = x > 1 ? x : 1; for (i = 0; i < 60; ++i) r = (r + x / r) / 2; return r }
  function abs(x) { return x < 0 ? -x : x }
  FNR == 1 { next }
  FILENAME == "/tmp/pose.csv" { np++; pt[np] = $1; p0[np] = $2; p1[np] = $3; p2[np] = $4; next }
  { for (i = 0; i < 3; ++i) e[i] = ($(7 + i) - $(10 + i)) * 57.29577951308232 }
  $4 == 2 { n++; for (i = 0; i < 3; ++i) { s += e[i] * e[i]; a = abs(e[i]); if (a > mx) mx = a } }
  $4 == 4 && ($3 == "enabled" || $3 == "moving") {
    done = 1; worst = 0; t_sync = $28 - 500000
    for (i = 0; i < 3; ++i) { a = abs(e[i]); if (a > worst) worst = a; qd[i] = $(7 + i); q[i] = $(10 + i) }
  }
  END {
    if (!done) { print "vcan_two_process: FAIL: no telemetry record with the motion done"; exit 1 }
    for (j = 1; j <= np && pt[j] < t_sync; ++j) {}
    if (j > np || pt[j] - t_sync > 500000) { print "vcan_two_process: FAIL: no pose logged at the final cycle s SYNC"; exit 1 }
    tr[0] = p0[j]; tr[1] = p1[j]; tr[2] = p2[j]; true_worst = 0
    for (i = 0; i < 3; ++i) { a = abs(qd[i] - tr[i]) * 57.29577951308232; if (a > true_worst) true_worst = a }
    if (n > 0) printf "vcan_two_process: tracking during eq. 36 (%d cycles, the firmware s estimate): per-axis RMS %.4f deg, max %.4f deg (reported, not asserted)\n", n, root(s / (3 * n)), mx
    printf "vcan_two_process: final pose q_d = (%.5f, %.5f, %.5f) rad; true q (hip-sim) = (%.5f, %.5f, %.5f) rad, worst axis error %.4f deg; firmware estimate (%.5f, %.5f, %.5f) rad, %.4f deg (tolerance %.2f)\n", qd[0], qd[1], qd[2], tr[0], tr[1], tr[2], true_worst, q[0], q[1], q[2], worst, tol
    if (true_worst > tol) { print "vcan_two_process: FAIL: the final pose was not reached (true pose)"; exit 1 }
    if (worst > tol) { print "vcan_two_process: FAIL: the final pose was not reached (firmware estimate)"; exit 1 }
  }' /tmp/pose.csv /tmp/telemetry.csv || exit 1
echo "vcan_two_process: OK: configured, enabled, eq. 36 run, final pose reached, every drive disabled at exit"
exit 0
