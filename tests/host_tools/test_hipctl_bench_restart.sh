#!/usr/bin/env bash
# tests/host_tools/test_hipctl_bench_restart.sh HIPCTL HIP_FIRMWARE HIP_SIM PARAMS: a drive that
# reboots, a controller that stops answering and a controller that is killed and started again,
# with hip-firmware and hip-sim (drives + plant, PARAMS on both sides) as two processes over the
# software bus, inside tests/hal/run_in_netns.sh.
#  1. drive reboot: NMT reset node 2 from the bus (`hipctl can send`); the firmware configures the
#     drive again, stays in fault with it disabled, and reset + enable bring the joint back.
#  2. the controller stops answering (SIGSTOP): `hipctl move`, `hipctl record` and `hipctl jog`,
#     which wait on it, end within a few seconds with "stopped answering" and exit 1.
#  3. `config restore` while the controller runs is refused before it sends anything (exit 1),
#     and the controller stays enabled.
#  4. master restart: the firmware is killed (SIGKILL) and started again; the new one takes the
#     drives over (configured, running or faulted: it configures them again) and reset + enable
#     bring the joint back, with no restart of hip-sim.
set -u
hipctl="$1"; fw="$2"; sim="$3"; params="$4"
bus="udp:239.74.163.2:43176"
. "$(dirname "$0")/bench_up.sh"  # tmp, pids, cleanup at exit; fail() with logs; chrt when root
sim_opts=(--params "$params")
fw_opts=(--assume-home-pose --config "$params")
bench_start
fw_pid=${pids[1]}
bench_stable_ready
bench_enable

# Resets until the controller is ready and stays so (a reset before the drive is configured again
# is answered, and the fault latches again: that is the safe mode), then enables.
# Back to enabled by commands only: reset while in fault; a held joint (drives still powered,
# the fault-reaction policy) comes back enabled from the reset itself, one whose drives were
# switched off comes back ready and gets an enable.
recover_to_enabled() {
  local out mode
  for _ in $(seq 30); do
    mode="$("$hipctl" status --bus "$bus" 2>/dev/null | sed -n 's/^mode *\([a-z_]*\).*/\1/p')"
    case "$mode" in
      fault) out="$(timeout 10 "$hipctl" reset --bus "$bus" 2>&1)" || fail "reset: $out" ;;
      ready) bench_enable; return 0 ;;
      enabled)
        sleep 0.3
        "$hipctl" status --bus "$bus" 2>/dev/null | grep -q '^mode *enabled' && return 0 ;;
    esac
    sleep 0.3
  done
  fail "the controller never came back enabled: $("$hipctl" status --bus "$bus" 2>&1 | head -3 | tr '\n' ' ')"
}

# 1. drive 2 reboots.
out="$("$hipctl" can send "$bus" '000#8102' 2>&1)" || fail "can send NMT reset node 2: $out"
sleep 1.0
st="$("$hipctl" status --bus "$bus" 2>&1)"
printf '%s\n' "$st" | grep -q '^mode *fault' || fail "drive 2 rebooted, but the controller is not in fault: $st"
recover_to_enabled
echo "drive reboot: reconfigured, held in fault until reset, enabled again"

# 2. the controller stops answering while hipctl waits on it.
timeout 30 "$hipctl" record --bus "$bus" --out "$tmp/rec" --for 25 > "$tmp/rec.out" 2>&1 & rec=$!
timeout 30 "$hipctl" move --bus "$bus" --to 4,0,0 --deg --time 8 --timeout 2 > "$tmp/move.out" 2>&1 & mv=$!
# Stopped once the move is under way (its start answered), so that what ends it is the silence.
wait_for_line() {  # FILE TEXT: up to 10 s
  for _ in $(seq 100); do grep -q "$2" "$1" 2>/dev/null && return 0; sleep 0.1; done
  fail "no '$2' in $1: $(cat "$1")"
}
wait_for_line "$tmp/move.out" ': accepted'
kill -STOP "$fw_pid"
t0=$(date +%s.%N)
wait $mv; rc_move=$?
wait $rec; rc_rec=$?
t1=$(date +%s.%N)
kill -CONT "$fw_pid"
[ $rc_move -eq 1 ] && grep -q '^hipctl: error: move: the controller on .* stopped answering: no status frame for' "$tmp/move.out" ||
  fail "move against a stopped controller: exit $rc_move: $(tail -3 "$tmp/move.out")"
[ $rc_rec -eq 1 ] && grep -q 'record: the controller on .* stopped answering' "$tmp/rec.out" ||
  fail "record against a stopped controller: exit $rc_rec: $(tail -3 "$tmp/rec.out")"
awk -v a="$t0" -v b="$t1" 'BEGIN { exit !(b - a < 8) }' || fail "move/record took $(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }') s to notice"
sleep 0.5
recover_to_enabled
timeout 30 "$hipctl" jog --bus "$bus" --motor 1 --velocity 0.05 --for 20 --timeout 2 > "$tmp/jog.out" 2>&1 & jg=$!
sleep 1.5
kill -STOP "$fw_pid"
wait $jg; rc_jog=$?
kill -CONT "$fw_pid"
[ $rc_jog -eq 1 ] && grep -q '^hipctl: error: jog: the controller on .* stopped answering' "$tmp/jog.out" ||
  fail "jog against a stopped controller: exit $rc_jog: $(tail -3 "$tmp/jog.out")"
echo "a stopped controller: move, record and jog end with 'stopped answering', exit 1"

# 3. config restore under a running controller: refused, nothing written, still enabled.
sleep 0.5
recover_to_enabled
printf '0x6065:00 u32 4000  # following error window\n' > "$tmp/drive2.cfg"
timeout 20 "$hipctl" dump --bus "$bus" --timeout 2 > "$tmp/restore_mon.txt" 2>&1 & mon=$!
sleep 0.2
out="$(timeout 20 "$hipctl" config restore 2 "$tmp/drive2.cfg" --bus "$bus" 2>&1)"; rc=$?
wait $mon
[ $rc -eq 1 ] && printf '%s\n' "$out" | grep -q 'restore refused: a controller is running the drives on .*nothing was written' ||
  fail "config restore under a running controller: exit $rc: $out"
grep -q 'SDO request to 2' "$tmp/restore_mon.txt" && fail "config restore sent to node 2: $(grep -m2 -E '602' "$tmp/restore_mon.txt")"
"$hipctl" status --bus "$bus" 2>/dev/null | grep -q '^mode *enabled' || fail "the controller left enabled after a refused restore"
echo "config restore under a running controller: refused, nothing sent, still enabled"

# 4. the firmware is killed and started again.
sleep 0.5
recover_to_enabled
kill -KILL "$fw_pid"; wait "$fw_pid" 2>/dev/null
sleep 0.5
mv "$tmp/fw.out" "$tmp/fw_first.out"
"${rt[@]}" "$fw" --bus "$bus" "${fw_opts[@]}" > "$tmp/fw.out" 2>&1 & fw_pid=$!; pids+=($fw_pid)
for _ in $(seq 60); do
  "$hipctl" status --bus "$bus" 2>/dev/null | grep -Eq '^mode *(ready|fault)' && break
  sleep 0.1
done
"$hipctl" status --bus "$bus" 2>/dev/null | grep -Eq '^mode *(ready|fault)' ||
  fail "the restarted firmware did not take the drives over: $("$hipctl" status --bus "$bus" 2>&1 | head -3 | tr '\n' ' ')"
recover_to_enabled
kill -INT "$fw_pid"; wait "$fw_pid"; rc=$?
[ $rc -eq 0 ] || fail "the restarted firmware's shutdown: exit $rc"
grep -q 'shutdown: drives disabled' "$tmp/fw.out" || fail "the restarted firmware's shutdown was not confirmed"
echo "master restart: the new firmware took the drives over, enabled, shut down cleanly"
echo "hipctl against a rebooting drive and a restarted hip-firmware: ok"
