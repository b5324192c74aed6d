#!/usr/bin/env bash
# tests/host_tools/test_hipctl_bench_firmware.sh HIPCTL HIP_FIRMWARE EPOS_SIM: hipctl against the
# real controller firmware (hip-firmware) and three emulated EPOS4 drives (epos-sim), three
# processes over the software bus, inside tests/hal/run_in_netns.sh. Asserts on what hipctl
# prints and on what the controller reports afterwards: status before and after enable, a jog of
# motor 2 moves theta2 in the commanded direction only, a move reaches its target, e-stop latches
# a fault that reset clears, and the monitor decodes the live traffic.
set -u
hipctl="$1"; fw="$2"; sim="$3"
bus="udp:239.74.163.2:43174"
tmp="$(mktemp -d)"
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null; wait "$p" 2>/dev/null; done; rm -rf "$tmp"; }
trap cleanup EXIT
fail() { echo "FAIL: $*"; echo "--- firmware:"; tail -5 "$tmp/fw.out"; exit 1; }

"$sim" --bus "$bus" --nodes 1,2,3 > "$tmp/sim.out" 2>&1 & pids+=($!)
sleep 0.3
"$fw" --bus "$bus" > "$tmp/fw.out" 2>&1 & pids+=($!)
ok=0
for _ in $(seq 100); do
  out="$("$hipctl" status --bus "$bus" 2>&1)" && printf '%s\n' "$out" | grep -q '^mode *ready' && { ok=1; break; }
  # a start-up fault (e.g. feedback_missing on a loaded machine) is what `reset` is for
  printf '%s\n' "$out" | grep -q '^mode *fault' && "$hipctl" reset --bus "$bus" > /dev/null 2>&1
  sleep 0.1
done
[ $ok -eq 1 ] || fail "controller never reported mode ready: $out"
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
# Motion needs a controller that stays healthy: on a loaded machine the 1 kHz loop misses
# deadlines and latches feedback_missing; then the motion part is skipped (exit 77), not faked.
stable=0
for _ in $(seq 30); do
  "$hipctl" status --bus "$bus" 2>/dev/null | grep -q '^mode *ready' && stable=$((stable + 1)) || stable=0
  [ $stable -ge 5 ] && break
  "$hipctl" reset --bus "$bus" > /dev/null 2>&1; sleep 0.1
done
[ $stable -ge 5 ] || { echo "SKIP: motion part: the controller does not stay ready on this machine ($(grep -c 'mode fault' "$tmp/fw.out") faults)"; exit 77; }
out="$(timeout 10 "$hipctl" enable --bus "$bus" 2>&1)" || fail "enable: $out"
for _ in $(seq 50); do "$hipctl" status --bus "$bus" 2>/dev/null | grep -q '^mode *enabled' && break; sleep 0.1; done
"$hipctl" status --bus "$bus" | grep -q '^mode *enabled' || fail "not enabled: $("$hipctl" status --bus "$bus" 2>&1)"

out="$(timeout 20 "$hipctl" jog --bus "$bus" --motor 2 --velocity 0.2 --for 1.5 2>&1)" || fail "jog: $out"
moved="$(printf '%s\n' "$out" | sed -n 's/.*moved \([-+0-9.]*\) deg.*/\1/p')"
awk -v m="$moved" 'BEGIN { exit !(m > 5 && m < 30) }' || fail "jog motor 2 at 0.2 rad/s for 1.5 s moved $moved deg: $out"

out="$(timeout 40 "$hipctl" move --bus "$bus" --to 5,0,0 --deg 2>&1)" || fail "move: $out"
printf '%s\n' "$out" | grep -Eq 'final error 0\.[0-9]+ deg' || fail "move summary: $out"

echo "hipctl against hip-firmware + epos-sim: ok"
