#!/usr/bin/env bash
# tests/host_tools/test_hipctl_capture.sh HIPCTL HIP_FIRMWARE HIP_SIM PYTHON: `hipctl capture`
# against hip-firmware and hip-sim (drives and plant in real time) over the software bus, inside
# tests/hal/run_in_netns.sh: a 1.5 s capture across a 1 s move holds every cycle (1500 rows, no
# gaps: hipctl fails otherwise), stamps rising by about one period, the move in the desired
# angles and rates and the measured angles following them; a --for beyond the capacity is bad
# input (one line, exit 2) and a bad --out is refused before the bus is touched.
set -u
hipctl="$1"; fw="$2"; sim="$3"; py="$4"
bus="udp:239.74.163.2:43183"
. "$(dirname "$0")/bench_up.sh"  # tmp, pids, cleanup at exit; fail() with logs; chrt when root
# The capture on a fresh bench, repeated at most twice only when it failed during a proven stall
# of the machine (bench_up.sh, bench_attempts): a stall spreads the cycles the capture checks.
attempt() {
  bench_start
  bench_stable_ready
  bench_enable

  (sleep 0.2; timeout 10 "$hipctl" move --bus "$bus" --to 4,-3,2 --deg --time 1 > "$tmp/move.out" 2>&1) &
  mover=$!
  out="$(timeout 60 "$hipctl" capture --bus "$bus" --for 1.5 --out "$tmp/cap.csv" 2>&1)"; rc=$?
  wait $mover || fail "move: $(cat "$tmp/move.out")"
  [ $rc -eq 0 ] || fail "capture: exit $rc: $out"
  echo "$out"
  # The last stamp is the 1500th cycle's start: 1.499 s after the first on schedule, later by that
  # cycle's own lateness (a woken process on a shared machine: up to a few ms) and by what the
  # missed deadlines slipped the schedule (each at most the longest interval less one period).
  printf '%s\n' "$out" | grep -Eq '^capture: 1500 cycles, no gaps \(t 0 to [0-9.]+ s; cycle interval' || fail "capture: $out"
  printf '%s\n' "$out" | sed -n 's/^capture: 1500 cycles, no gaps (t 0 to \([0-9.]*\) s; cycle interval [0-9.]*-\([0-9.]*\) ms; \([0-9]*\) deadline misses.*/\1 \2 \3/p' |
    awk '{ late = 0.005 + $3 * ($2 - 1) / 1000; exit !(NF == 3 && $1 >= 1.490 && $1 <= 1.499 + late) }' ||
    fail "capture: the last stamp is not 1.499 s plus the lateness its deadline misses explain: $out"

  "$py" - "$tmp/cap.csv" <<'PY' || fail "capture CSV check"
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert len(rows) == 1500, len(rows)
t = [float(r["t"]) for r in rows]
d = [b - a for a, b in zip(t, t[1:])]
assert min(d) > 0, min(d)
mean = (t[-1] - t[0]) / (len(t) - 1)
assert abs(mean - 1e-3) < 2e-5, mean
moving = [r for r in rows if r["mode"] == "4"]
assert len(moving) > 900, len(moving)
rate = max(abs(float(r["thetadot_desired1"])) + abs(float(r["thetadot_desired2"])) + abs(float(r["thetadot_desired3"])) for r in rows)
assert rate > 0.05, rate
err = max(abs(float(r["theta%d" % k]) - float(r["theta_desired%d" % k])) for r in moving for k in (1, 2, 3))
print("capture: %d moving cycles, peak desired rate sum %.3f rad/s, max |theta - theta_desired| %.5f rad, interval %.4f-%.4f ms"
      % (len(moving), rate, err, 1e3 * min(d), 1e3 * max(d)))
assert err < 0.0025, err  # near the measured tracking error of this move
PY

  out="$("$hipctl" capture --bus "$bus" --for 9 --out "$tmp/big.csv" 2>&1)"; rc=$?
  [ $rc -eq 2 ] && [ "$(printf '%s\n' "$out" | wc -l)" -eq 1 ] &&
    printf '%s\n' "$out" | grep -q 'capacity of 8192 cycles' || fail "capture beyond the capacity: exit $rc: $out"
}
bench_attempts "the capture" attempt
out="$("$hipctl" capture --bus nonsense --for 1 --out "$tmp/nodir/x.csv" 2>&1)"; rc=$?
[ $rc -eq 2 ] && printf '%s\n' "$out" | grep -q -- '--out' || fail "bad --out: exit $rc: $out"
echo "hipctl capture: ok"
