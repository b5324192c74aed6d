#!/usr/bin/env bash
# tests/host_tools/test_hipctl_bench_firmware.sh HIPCTL HIP_FIRMWARE HIP_SIM: hipctl against the
# real controller firmware (hip-firmware) and hip-sim (three emulated EPOS4 drives and the plant), three
# processes over the software bus, inside tests/hal/run_in_netns.sh. Asserts on what hipctl
# prints and on what the controller reports afterwards: status before and after enable, a jog of
# motor 2 moves theta2 in the commanded direction only, a move reaches its target, a move --time
# takes that long, refusals (too short, outside the workspace) are bad input, run FILE uploads
# the table (seen on the bus by the monitor) and plays it to its last pose, e-stop latches a
# fault that reset clears, and the monitor decodes the live traffic.
set -u
hipctl="$1"; fw="$2"; sim="$3"
bus="udp:239.74.163.2:43174"
. "$(dirname "$0")/bench_up.sh"  # tmp, pids, cleanup at exit; fail() with logs; chrt when root
# The session on a fresh bench, repeated at most twice only when it failed during a proven stall
# of the machine (bench_up.sh, bench_attempts).
attempt() {
  bench_start
  bench_stable_ready  # a fault at start-up fails here
  grep -q '^hip-firmware: heartbeats: the drives hold by themselves 200 ms after the controller.s last, drive_heartbeat_lost 200 ms after a drive.s last (set on the command line)$' "$tmp/fw.out" ||
    fail "the firmware's start-up lines do not name the bench's heartbeat watches"
  grep -q '^hip-firmware: software bus: .* feedback_missing after 200 cycles without one, .*(set on the command line)$' "$tmp/fw.out" ||
    fail "the firmware's start-up lines do not name the bench's feedback tolerance"
  out="$("$hipctl" status --bus "$bus" 2>&1)" || fail "status: $out"
  printf '%s\n' "$out" | grep -Eq '^pose q +alpha' || fail "status lacks the pose: $out"
  printf '%s\n' "$out" | grep -Eq '^bus load +[0-9.]+ %' || fail "status lacks the bus load: $out"

  timeout 10 "$hipctl" dump --bus "$bus" --count 300 --timeout 5 > "$tmp/mon.txt" || fail "dump on a live bus"
  grep -q 'SYNC' "$tmp/mon.txt" || fail "monitor: no SYNC: $(head "$tmp/mon.txt")"
  grep -Eq 'StatusMode mode=[0-9]\((ready|fault|enabled)\)' "$tmp/mon.txt" || fail "monitor: no decoded StatusMode"

  # The round trip: every command gets the controller's reply (accepted, or refused by name).
  out="$(timeout 10 "$hipctl" estop --bus "$bus" 2>&1)" || fail "estop: $out"
  [ "$out" = "emergency stop: accepted" ] || fail "estop: $out"
  sleep 0.2
  "$hipctl" status --bus "$bus" | grep -q '^mode *fault' || fail "no fault after estop: $("$hipctl" status --bus "$bus" 2>&1)"
  out="$(timeout 10 "$hipctl" enable --bus "$bus" 2>&1)"; rc=$?
  [ $rc -eq 1 ] && printf '%s\n' "$out" | grep -q 'enable: refused: ' || fail "enable while faulted: exit $rc: $out"
  out="$(timeout 10 "$hipctl" reset --bus "$bus" 2>&1)" || fail "reset: $out"
  # The e-stop held the joint with the drives powered (the fault-reaction policy): the reset
  # returns the controller to enabled, holding, and it stays so without a fault.
  bench_stable_mode enabled

  out="$(timeout 20 "$hipctl" jog --bus "$bus" --motor 2 --velocity 0.2 --for 1.5 2>&1)" || fail "jog: $out"
  moved="$(printf '%s\n' "$out" | sed -n 's/.*moved \([-+0-9.]*\) deg.*/\1/p')"
  awk -v m="$moved" 'BEGIN { exit !(m > 5 && m < 30) }' || fail "jog motor 2 at 0.2 rad/s for 1.5 s moved $moved deg: $out"

  out="$(timeout 40 "$hipctl" move --bus "$bus" --to 5,0,0 --deg 2>&1)" || fail "move: $out"
  printf '%s\n' "$out" | grep -Eq 'final error 0\.[0-9]+ deg' || fail "move summary: $out"

  # move --time: the controller plans the move to take that long (the summary says how long it took).
  out="$(timeout 40 "$hipctl" move --bus "$bus" --to -4,3,2 --deg --time 2 2>&1)" || fail "move --time 2: $out"
  printf '%s\n' "$out" | grep -q 'move to -4.00 3.00 2.00 deg in 2 s: accepted' || fail "move --time: $out"
  took="$(printf '%s\n' "$out" | sed -n 's/^done in \([0-9.]*\) s.*/\1/p')"
  awk -v t="$took" 'BEGIN { exit !(t >= 1.9 && t <= 2.8) }' || fail "move --time 2 took $took s: $out"
  printf '%s\n' "$out" | grep -Eq 'final error 0\.[0-9]+ deg' || fail "move --time summary: $out"
  # A duration the limits do not allow, and a pose outside the workspace: refused, bad input (exit 2).
  out="$(timeout 10 "$hipctl" move --bus "$bus" --to 30,0,0 --deg --time 0.2 2>&1)"; rc=$?
  [ $rc -eq 2 ] && printf '%s\n' "$out" | grep -q 'too short for the controller' || fail "move too fast: exit $rc: $out"
  out="$(timeout 10 "$hipctl" move --bus "$bus" --to 0,0,60 --deg 2>&1)"; rc=$?
  [ $rc -eq 2 ] && printf '%s\n' "$out" | grep -q 'move: refused: target outside the workspace' || fail "move out of workspace: exit $rc: $out"

  # run FILE: uploaded into the controller's table, then played; the bus carries the upload.
  awk 'BEGIN { print "t,alpha,beta,gamma"; for (k = 0; k <= 40; ++k) { t = k * 0.05; printf "%.3f,%.5f,%.5f,0\n", t, 0.04 * (1 - cos(3.14159 * t / 2)), -0.025 * (1 - cos(3.14159 * t / 2)) } }' > "$tmp/traj.csv"
  timeout 15 "$hipctl" dump --bus "$bus" --timeout 3 > "$tmp/upload_mon.txt" 2>&1 & mon=$!
  sleep 0.3
  out="$(timeout 40 "$hipctl" run --bus "$bus" "$tmp/traj.csv" 2>&1)" || fail "run FILE: $out"
  printf '%s\n' "$out" | grep -q '^uploaded 41 rows (2.00 s of trajectory)' || fail "run FILE upload: $out"
  printf '%s\n' "$out" | grep -q "run $tmp/traj.csv: accepted" || fail "run FILE: $out"
  printf '%s\n' "$out" | grep -Eq '^done in [0-9.]+ s: mode enabled' || fail "run FILE summary: $out"
  wait $mon
  grep -q 'HostTablePose row=40' "$tmp/upload_mon.txt" || fail "monitor: no HostTablePose row 40: $(grep -m3 HostTable "$tmp/upload_mon.txt")"
  grep -q 'HostTableTime row=20 t=1' "$tmp/upload_mon.txt" || fail "monitor: no HostTableTime row 20: $(grep -m3 HostTableTime "$tmp/upload_mon.txt")"
  out="$("$hipctl" status --bus "$bus" 2>&1)" || fail "status after run: $out"
  printf '%s\n' "$out" | grep -q '^mode *enabled' || fail "status after run: $out"
  # the file's last pose, reached at rest: alpha 0.08 rad = 4.58 deg, beta -0.05 rad = -2.86 deg
  printf '%s\n' "$out" | awk '/^pose q/ { exit !($4 > 4.0 && $4 < 5.2 && $6 > -3.4 && $6 < -2.3) }' || fail "pose after run FILE: $out"

  # A table that ends moving: played, then the controller's stop passes its last row; hipctl warns
  # after the acceptance and says by how much, and the pose ends there (alpha ends at 0.10 rad
  # moving at 0.02 rad/s).
  awk 'BEGIN { print "t,alpha,beta,gamma"; for (k = 0; k <= 20; ++k) { t = k * 0.05; printf "%.3f,%.5f,-0.05,0\n", t, 0.08 + 0.02 * t } }' > "$tmp/moving_end.csv"
  out="$(timeout 40 "$hipctl" run --bus "$bus" "$tmp/moving_end.csv" 2>&1)" || fail "run a table ending moving: $out"
  printf '%s\n' "$out" | grep -q "run $tmp/moving_end.csv: accepted" || fail "run ending moving: $out"
  warning="$(printf '%s\n' "$out" | grep "hipctl: warning: $tmp/moving_end.csv:22: the table ends moving (alpha at 0.020 rad/s)")" \
    || fail "run ending moving: no warning naming the last row and the rate: $out"
  past="$(printf '%s\n' "$warning" | sed -n 's/.*passes the last row by \([0-9.]*\) rad.*/\1/p')"
  [ -n "$past" ] || fail "run ending moving: the warning does not say by how much: $warning"
  out="$("$hipctl" status --bus "$bus" 2>&1)" || fail "status after the moving end: $out"
  printf '%s\n' "$out" | awk -v p="$past" '/^pose q/ { want = (0.10 + p) * 57.29578; exit !($4 > want - 0.15 && $4 < want + 0.15) }' \
    || fail "pose after a table ending moving: want alpha (0.10 + $past) rad: $out"

  # record while a timed move runs: the live telemetry (the controller's status) and the raw bus
  # (1 kHz SYNC) land in DIR; plot renders it; then disable leaves the controller ready.
  "$hipctl" record --bus "$bus" --out "$tmp/rec" --for 1.5 > "$tmp/rec.out" 2>&1 & rec=$!
  sleep 0.2
  out="$(timeout 20 "$hipctl" move --bus "$bus" --to 0,0,0 --deg --time 1 2>&1)" || fail "move during record: $out"
  wait $rec || fail "record: $(cat "$tmp/rec.out")"
  grep -Eq 'recorded [0-9]+ frames' "$tmp/rec.out" || fail "record: $(cat "$tmp/rec.out")"
  rows=$(($(wc -l < "$tmp/rec/telemetry.csv") - 1))
  [ "$rows" -ge 50 ] || fail "record: only $rows telemetry rows in 1.5 s: $(head -3 "$tmp/rec/telemetry.csv")"
  syncs=$(grep -c ' 080#' "$tmp/rec/bus.log")
  [ "$syncs" -ge 1000 ] || fail "record: only $syncs SYNC frames in 1.5 s of bus log"
  out="$("$hipctl" plot "$tmp/rec" --png 2>&1)" || fail "plot: $out"
  [ -s "$tmp/rec/telemetry.png" ] || fail "plot: no telemetry.png: $out"
  out="$(timeout 10 "$hipctl" disable --bus "$bus" 2>&1)" || fail "disable: $out"
  for _ in $(seq 30); do "$hipctl" status --bus "$bus" 2>/dev/null | grep -q '^mode *ready' && break; sleep 0.1; done
  out="$("$hipctl" status --bus "$bus" 2>&1)"
  printf '%s\n' "$out" | grep -q '^mode *ready' || fail "status after disable: $out"
}
bench_attempts "the bench session" attempt
echo "hipctl against hip-firmware + hip-sim: ok"
