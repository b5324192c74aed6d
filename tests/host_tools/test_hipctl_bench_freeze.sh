#!/usr/bin/env bash
# tests/host_tools/test_hipctl_bench_freeze.sh HIPCTL HIP_FIRMWARE HIP_SIM: the controller process
# frozen for 100 ms (SIGSTOP, SIGCONT) six times during eq. 36's trajectory (`hipctl run paper`),
# as this VM freezes a vCPU now and then, under bench_up.sh's lengthened watches (the drives hold
# the last torque for up to 200 ms, the controller tolerates 200 cycles without feedback). The run
# must end without a fault: the controller's first step after a freeze integrates the 100 ms that
# passed (controller.hpp, kMaxStepGapPeriods), so the joint's motion over the freeze reads as the
# rate it had. With the gap clamped to 20 periods it read as five times that, and the first freeze
# tripped overspeed. Inside tests/hal/run_in_netns.sh.
set -u
hipctl="$1"; fw="$2"; sim="$3"
bus="udp:239.74.163.2:43185"
. "$(dirname "$0")/bench_up.sh"  # tmp, pids, cleanup at exit; fail() with both logs; chrt when root
bench_start
bench_stable_ready
bench_enable
fw_pid=${pids[1]}  # bench_start starts hip-sim, then hip-firmware
timeout 30 "$hipctl" run paper --bus "$bus" > "$tmp/run.out" 2>&1 &
run_pid=$!
sleep 0.3
for _ in 1 2 3 4 5 6; do
  sleep 0.6
  kill -STOP "$fw_pid"; sleep 0.1; kill -CONT "$fw_pid"
done
wait "$run_pid"; rc=$?
tail -2 "$tmp/run.out"
[ $rc -eq 0 ] || fail "the paper trajectory through six 100 ms freezes: exit $rc: $(tail -2 "$tmp/run.out" | tr '\n' ' ')"
grep -q '^done in [0-9.]* s: mode enabled' "$tmp/run.out" || fail "the run did not end enabled: $(tail -1 "$tmp/run.out")"
[ "$(bench_faults)" -eq 0 ] || fail "a fault latched: $(grep '^hip-firmware: fault ' "$tmp/fw.out" | tail -1)"
echo "hipctl run paper through six 100 ms freezes of the controller: ok"
