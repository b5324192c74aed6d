#!/usr/bin/env bash
# tests/host_tools/test_hipctl_jog_tui.sh HIPCTL HIP_FIRMWARE HIP_SIM: the interactive `hipctl jog`
# driven through tmux (send-keys, capture-pane) against hip-firmware + hip-sim over the software
# bus (inside tests/hal/run_in_netns.sh). A held key (bytes every 40 ms, as keyboard auto-repeat
# sends them) moves the right joint in the right direction and only that one; releasing it stops
# the joint within the controller's keepalive time (0.2 s); per-axis mode moves the platform axis;
# quit, SIGTERM and a killed tool: the terminal settings are restored (stty -a before = after), a
# killed tool stops the joint by the keepalive (host_keepalive_lost).
set -u
hipctl="$1"; fw="$2"; sim="$3"
bus="udp:239.74.163.3:43175"
for tool in tmux:tmux pgrep:procps; do
  command -v "${tool%%:*}" > /dev/null || { echo "FAIL: '${tool%%:*}' not found (Debian package ${tool#*:}: run scripts/setup)"; exit 1; }
done
. "$(dirname "$0")/bench_up.sh"  # tmp, pids and their cleanup; fail() with both logs
sock="$tmp/tmux.sock"
T() { tmux -S "$sock" "$@"; }
bench_on_exit() { T kill-server 2>/dev/null; }

# motors line of `hipctl status` -> "theta1 theta2 theta3" (deg); pose line -> "alpha beta gamma"
motors() { "$hipctl" status --bus "$bus" | sed -n 's/^motors *theta1 *\([-0-9.]*\) *theta2 *\([-0-9.]*\) *theta3 *\([-0-9.]*\) deg.*/\1 \2 \3/p'; }
pose() { "$hipctl" status --bus "$bus" | sed -n 's/^pose q *alpha *\([-0-9.]*\) *beta *\([-0-9.]*\) *gamma *\([-0-9.]*\) deg.*/\1 \2 \3/p'; }
# check "A" "B" AWK-CONDITION MESSAGE: a and b are the triples, a1..a3, b1..b3 in the condition
check() { awk -v a="$1" -v b="$2" "BEGIN { split(a, A, \" \"); split(b, B, \" \"); a1=A[1]; a2=A[2]; a3=A[3]; b1=B[1]; b2=B[2]; b3=B[3]; d1=b1-a1; d2=b2-a2; d3=b3-a3; exit !($3) }" || fail "$4 (before: $1, after: $2)"; }
pane() { T capture-pane -p -t jog 2>/dev/null; }
wait_pane() { for _ in $(seq 100); do pane | grep -q -- "$1" && return 0; sleep 0.05; done; fail "pane never showed '$1': $(pane)"; }
# hold_key KEY SECONDS: key repeats every ~40 ms for SECONDS of wall time (each send-keys is a
# process of its own, so the repeats are counted against the clock, not counted out).
hold_key() {
  local end; end=$(( $(date +%s%N) + $(awk -v s="$2" 'BEGIN { printf "%d", s * 1e9 }') ))
  while [ "$(date +%s%N)" -lt "$end" ]; do T send-keys -t jog "$1"; sleep 0.04; done
}
start_ui() {
  rm -f "$tmp/rc" "$tmp/stty.before" "$tmp/stty.after"
  T new-session -d -s jog -x 140 -y 30 \
    "stty -a > $tmp/stty.before; echo \$\$ > $tmp/shell.pid; $hipctl jog --bus $bus; echo \$? > $tmp/rc; stty -a > $tmp/stty.after; sleep 60"
  wait_pane "x quit"
}
ui_pid() { pgrep -P "$(cat "$tmp/shell.pid")" -x hipctl; }
wait_rc() { for _ in $(seq 100); do [ -s "$tmp/rc" ] && [ -s "$tmp/stty.after" ] && return 0; sleep 0.05; done; fail "jog UI did not exit: $(pane)"; }

# The session on a fresh bench, repeated at most twice only when it failed during a proven stall
# of the machine (bench_up.sh, bench_attempts).
attempt() {
  bench_start
  bench_stable_ready
  bench_enable

  # 1. Per motor: hold w (motor 2 +) for 1.5 s at the default 0.1 rad/s.
  start_ui
  m0="$(motors)"
  hold_key w 1.5
  pane | grep -q 'streaming  sent +0.000 +0.100 +0.000' || fail "while w is held the UI streams motor 2 +0.1 rad/s: $(pane)"
  sleep 0.2  # released: the UI stops within its repeat hold (0.12 s), the ramp takes 25 ms
  m1="$(motors)"
  sleep 0.6
  m2="$(motors)"
  check "$m0" "$m1" "d2 > 5 && d2 < 14" "motor 2 moved about 0.1 rad/s * 1.5 s = 8.6 deg in + direction"
  check "$m0" "$m1" "d1 < 1 && d1 > -1 && d3 < 1 && d3 > -1" "motors 1 and 3 stayed put"
  check "$m1" "$m2" "d2 < 0.3 && d2 > -0.3" "motor 2 stopped within 0.2 s of the key's release"
  pane | grep -q 'sent +0.000 +0.000 +0.000' || fail "after the release the UI sends zero rates: $(pane)"
  # s (motor 2 -): back the other way.
  hold_key s 1.0
  sleep 0.3
  m3="$(motors)"
  check "$m2" "$m3" "d2 < -3 && d2 > -10" "s moves motor 2 in - direction"

  # 2. Per axis: m, then q (alpha +) at speed 0.2 rad/s (+).
  T send-keys -t jog m
  wait_pane "frame axis"
  T send-keys -t jog +
  wait_pane "speed 0.20 rad/s"
  p0="$(pose)"
  hold_key q 1.0
  sleep 0.3
  p1="$(pose)"
  check "$p0" "$p1" "d1 > 6 && d1 < 16" "axis alpha moved about 0.2 rad/s * 1 s = 11.5 deg in + direction"
  check "$p0" "$p1" "d2 < 1.5 && d2 > -1.5 && d3 < 1.5 && d3 > -1.5" "beta and gamma stayed put"

  # 3. Quit with x: exit 0, terminal restored.
  T send-keys -t jog x
  wait_rc
  [ "$(cat "$tmp/rc")" = 0 ] || fail "quit: exit $(cat "$tmp/rc")"
  cmp -s "$tmp/stty.before" "$tmp/stty.after" || fail "terminal not restored after quit: $(diff "$tmp/stty.before" "$tmp/stty.after")"
  T kill-session -t jog
  "$hipctl" status --bus "$bus" | grep -q '^mode *enabled' || fail "after quit the controller is not back in enabled: $("$hipctl" status --bus "$bus" 2>&1)"

  # 4. SIGTERM while a key is held: the UI stops the jog, restores the terminal, exits 1.
  start_ui
  hold_key e 0.5 & hk=$!
  sleep 0.3
  kill -TERM "$(ui_pid)"
  wait "$hk"  # only the key sender: the simulator and firmware are background jobs too
  wait_rc
  [ "$(cat "$tmp/rc")" = 1 ] || fail "SIGTERM: exit $(cat "$tmp/rc")"
  cmp -s "$tmp/stty.before" "$tmp/stty.after" || fail "terminal not restored after SIGTERM"
  T kill-session -t jog
  sleep 0.3
  "$hipctl" status --bus "$bus" | grep -q '^mode *enabled' || fail "after SIGTERM the jog did not end: $("$hipctl" status --bus "$bus" 2>&1)"

  # 5. The tool is lost (SIGKILL) while motor 1 jogs: the controller's keepalive stops the joint.
  start_ui
  hold_key q 0.6
  kill -KILL "$(ui_pid)"
  k0="$(motors)"
  sleep 0.2
  k1="$(motors)"
  sleep 0.5
  k2="$(motors)"
  check "$k1" "$k2" "d1 < 0.3 && d1 > -0.3" "motor 1 stopped after the tool was killed"
  "$hipctl" status --bus "$bus" | grep -q 'host_keepalive_lost' || fail "no host_keepalive_lost after the tool died: $("$hipctl" status --bus "$bus" 2>&1)"
  : "$k0"
}
bench_attempts "the jog UI session" attempt
echo "hipctl jog UI through tmux against hip-firmware + hip-sim: ok"
