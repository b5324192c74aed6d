#!/usr/bin/env bash
# tests/host_tools/test_firmware_fault_exit.sh HIPCTL HIP_FIRMWARE HIP_SIM: hip-firmware's exit
# code says how the run ended (firmware/port/linux/main.cpp), against hip-sim over the software
# bus (inside tests/hal/run_in_netns.sh), with the leg payload, whose brake holds the joint while
# no firmware runs between the two sessions:
#  1. enabled, `hipctl estop` latches emergency_stop; SIGINT then shuts the drives down cleanly,
#     but the run ended in a fault: exit 3 and one line naming the fault (the first latched: on a
#     loaded machine a stall may have latched another one before the e-stop);
#  2. a new hip-firmware takes the drives over, estop -> reset -> enable: the fault was cleared,
#     so SIGINT ends a clean run: exit 0. Should a machine stall latch a fault after the reset
#     (status says fault just before the SIGINT), the run did end in a fault: exit 3 is asserted.
set -u
hipctl="$1"; fw="$2"; sim="$3"
bus="udp:239.74.163.7:43181"
. "$(dirname "$0")/bench_up.sh"  # tmp, pids, cleanup at exit; fail() with logs; chrt when root
params="$(cd "$(dirname "$0")/../../config" && pwd)/leg_payload.toml"
fw_opts=(--assume-home-pose --config "$params")
sim_opts=(--params "$params")

# Waits (up to 5 s) for MODE in hipctl status.
await_mode() {
  for _ in $(seq 50); do
    "$hipctl" status --bus "$bus" 2>/dev/null | grep -q "^mode *$1" && return 0
    sleep 0.1
  done
  fail "the controller never reported $1: $("$hipctl" status --bus "$bus" 2>&1 | head -2 | tr '\n' ' ')"
}

# 1. The run ends in a latched fault.
bench_start
fw_pid=${pids[1]}
bench_stable_ready
bench_enable
out="$(timeout 10 "$hipctl" estop --bus "$bus" --timeout 3 2>&1)" || fail "estop: $out"
await_mode fault
kill -INT "$fw_pid"; wait "$fw_pid"; rc=$?
grep -q 'shutdown: drives disabled' "$tmp/fw.out" || fail "the faulted run's shutdown was not confirmed"
[ $rc -eq 3 ] || fail "a run that ended in a fault: exit $rc (want 3)"
grep -Eq '^hip-firmware: the run ended with fault [a-z_]+ latched \(no reset\): exit 3$' "$tmp/fw.out" ||
  fail "no line naming the fault the run ended with"
echo "ended in a fault: shutdown confirmed, exit 3, the fault named"

# 2. The fault reset before the end: a clean run.
"${rt[@]}" "$fw" --bus "$bus" "${fw_opts[@]}" > "$tmp/fw.out" 2>&1 & fw_pid=$!; pids+=($fw_pid)
bench_stable_ready
bench_enable
out="$(timeout 10 "$hipctl" estop --bus "$bus" --timeout 3 2>&1)" || fail "estop: $out"
await_mode fault
out="$(timeout 10 "$hipctl" reset --bus "$bus" --timeout 3 2>&1)" || fail "reset after the estop: $out"
await_mode enabled
sleep 0.2
want=0
"$hipctl" status --bus "$bus" 2>/dev/null | grep -q '^mode *fault' && want=3
kill -INT "$fw_pid"; wait "$fw_pid"; rc=$?
[ $rc -eq $want ] || fail "a run whose fault was reset: exit $rc (want $want)"
if [ $want -eq 3 ]; then
  echo "fault reset, then a new fault latched (a stall of the machine): exit 3"
else
  echo "fault reset before the end: exit 0"
fi
echo "hip-firmware's exit code after a fault: ok"
