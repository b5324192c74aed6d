#!/usr/bin/env bash
# tests/host_tools/test_hipctl_operators.sh HIPCTL HIP_FIRMWARE HIP_SIM: two operators at once and
# what `hipctl status` and `hipctl reset` say, against hip-firmware and hip-sim over the software
# bus (three processes and several hipctl clients, inside tests/hal/run_in_netns.sh):
#  1. status names each drive's real state: disabled (power off) when ready, enabled when enabled;
#     recovery "no" and the nearest singularity with its margin;
#  2. one client jogs (`jog --for 8`), another gives estop -> reset -> enable: the jog client ends
#     at the e-stop, says it was stopped (exit 1, not success), and the joint does not move again;
#  3. the drives' process dies: status says the drives are not answering (not "enabled"), and a
#     reset whose fault latches again at once says so (exit 1), not "accepted".
set -u
hipctl="$1"; fw="$2"; sim="$3"
bus="udp:239.74.163.2:43176"
. "$(dirname "$0")/bench_up.sh"  # tmp, pids, cleanup at exit; fail() with logs; chrt when root
# The session on a fresh bench, repeated at most twice only when it failed during a proven stall
# of the machine (bench_up.sh, bench_attempts). Part 3 kills hip-sim on purpose: its gap is not
# in the proof (the proof reads hip-sim's log up to its death, the firmware's cycles run on).
attempt() {
  bench_start
  bench_stable_ready
  out="$("$hipctl" status --bus "$bus" 2>&1)" || fail "status: $out"
  for i in 1 2 3; do
    printf '%s\n' "$out" | grep -q "^drive $i *disabled (power off)$" || fail "status while ready, drive $i: $out"
  done
  printf '%s\n' "$out" | grep -q '^recovery *no$' || fail "status: recovery: $out"
  printf '%s\n' "$out" | grep -Eq '^nearest singularity +type [12] .*, margin [01]\.[0-9]{3} ' || fail "status: singularity: $out"
  bench_enable
  out="$("$hipctl" status --bus "$bus" 2>&1)" || fail "status: $out"
  for i in 1 2 3; do
    printf '%s\n' "$out" | grep -q "^drive $i *enabled$" || fail "status while enabled, drive $i: $out"
  done

  # 2. The stale jog: client A streams for 8 s; client B stops, resets and enables meanwhile.
  timeout 20 "$hipctl" jog --bus "$bus" --motor 2 --velocity 0.1 --for 8 > "$tmp/jog.out" 2>&1 & jg=$!
  sleep 1
  out="$(timeout 10 "$hipctl" estop --bus "$bus" 2>&1)" || fail "estop: $out"
  sleep 0.2
  out="$(timeout 10 "$hipctl" reset --bus "$bus" 2>&1)" || fail "reset after the estop: $out"
  printf '%s\n' "$out" | grep -q '^fault reset: accepted; mode enabled, no fault latched$' || fail "reset: $out"
  timeout 10 "$hipctl" enable --bus "$bus" > /dev/null 2>&1  # already enabled (the hold reaction): refused, harmless
  wait $jg; rc=$?
  [ $rc -eq 1 ] && grep -q '^hipctl: error: jog: stopped by the controller after [0-9.]* s: mode fault (emergency_stop); this jog does not resume' "$tmp/jog.out" ||
    fail "the stale jog client: exit $rc: $(tail -3 "$tmp/jog.out")"
  # It ended at the e-stop (about 1 s into its 8 s), not when its --for ran out.
  took="$(sed -n 's/.*stopped by the controller after \([0-9.]*\) s.*/\1/p' "$tmp/jog.out")"
  awk -v t="$took" 'BEGIN { exit !(t < 5) }' || fail "the stale jog client streamed for $took s of its 8"

  t1="$("$hipctl" status --bus "$bus" | awk '/^motors/ { print $5 }')"
  sleep 1
  out="$("$hipctl" status --bus "$bus" 2>&1)"
  t2="$(printf '%s\n' "$out" | awk '/^motors/ { print $5 }')"
  printf '%s\n' "$out" | grep -q '^mode *enabled' || fail "after the estop, reset and enable: $out"
  awk -v a="$t1" -v b="$t2" 'BEGIN { d = b - a; if (d < 0) d = -d; exit !(d < 0.3) }' ||
    fail "theta2 moved from $t1 to $t2 deg after the enable: nobody asked"
  echo "a stale jog stream: ended at the e-stop with 'stopped by the controller', no motion after the enable"

  # 3. The drives' process dies: no heartbeat, no TPDO.
  kill -9 "${pids[0]}"; wait "${pids[0]}" 2>/dev/null
  sleep 0.5
  out="$("$hipctl" status --bus "$bus" 2>&1)" || fail "status with the drives gone: $out"
  for i in 1 2 3; do
    printf '%s\n' "$out" | grep -q "^drive $i *not answering (heartbeat lost; last heard: " || fail "status, dead drive $i: $out"
  done
  out="$(timeout 10 "$hipctl" reset --bus "$bus" 2>&1)"; rc=$?
  [ $rc -eq 1 ] && printf '%s\n' "$out" | grep -q 'fault reset: accepted, but [a-z_]* latched again at once' ||
    fail "reset with the drives gone: exit $rc: $out"
}
bench_attempts "the operators session" attempt
echo "dead drives: status says not answering; reset says the fault latched again"
