#!/usr/bin/env bash
# tests/host_tools/test_hipctl_home.sh HIPCTL HIP_FIRMWARE HIP_SIM [CONFIG [FORM]]: `hipctl home` end to
# end, three processes over the software bus inside tests/hal/run_in_netns.sh: hip-sim powers the
# plant up at a pose drawn from a seed with its stops and index channels (--unknown-start 1);
# hip-firmware is told nothing: its default with the paper rig's incremental encoders is
# homing_required, where it refuses enable with that reason. hipctl home runs the sequence with
# the configured method (-1) and prints the offset of every axis and the time; the controller is
# then enabled and its pose agrees with the plant's true pose (hip-sim's pose log); a small move
# reaches its target; home is refused while enabled. Disabled again, `hipctl home --method
# stop-negative-index` (-2) homes on the other stops and indexes, and the pose agrees again.
# CONFIG (the firmware's --config) is a faster search (homing_fast.toml, homing_short.toml).
# FORM `short` (the default suite's form) ends after the first homing's pose check: one homing,
# one enable, no move and no second homing, so that fewer seconds are exposed to a stall; the
# full form (no FORM) runs every step above.
#
# A step that failed is repeated, at most twice, only when the logs prove a stall of the machine
# during it (bench_up.sh, "Stall proof"); a failure without one fails at once, with both logs.
set -u
hipctl="$1"; fw="$2"; sim="$3"; config="${4:-}"; form="${5:-full}"
bus="udp:239.74.163.2:43177"
. "$(dirname "$0")/bench_up.sh"  # tmp, pids, cleanup at exit; fail() with logs; chrt when root
sim_opts=(--unknown-start 1 --out "$tmp/sim" --pose-log "$tmp/pose.csv")
fw_opts=(--telemetry "$tmp/fw.csv")  # no --assume-home-pose: the default is homing_required
[ -n "$config" ] && fw_opts+=(--config "$config")
mkdir -p "$tmp/sim"
stalls=0
# step NAME RECOVER CMD...: runs CMD (its output in $out); on a failure during a proven stall,
# runs RECOVER and repeats, at most twice.
step() {
  local name=$1 recover=$2; shift 2
  local try gap
  bench_mark
  for try in 1 2 3; do
    out="$("$@" 2>&1)" && return 0
    gap=$(bench_longest_gap)
    bench_is_stall "$gap" || fail "$name: $out (longest gap $gap: not a stall)"
    stalls=$((stalls + 1))
    echo "environment: $name failed during a scheduler stall of $gap (attempt $try): $(printf '%s' "$out" | tail -1)"
    bench_mark  # the next attempt's window takes in the recovery: a stall there fails the attempt too
    [ $try -lt 3 ] && $recover
  done
  fail "$name: failed three times, each during a stall"
}
# After a fault: reset; the controller comes back in homing_required (offsets lost with a drive's
# quick stop? no: a homing that ended in a fault never set them), enabled (the hold policy) or ready.
recover_reset() {
  "$hipctl" reset --bus "$bus" > /dev/null 2>&1
  for _ in $(seq 50); do
    case "$("$hipctl" status --bus "$bus" 2>/dev/null | sed -n 's/^mode *\([a-z_]*\).*/\1/p')" in
      homing_required|ready|enabled) return 0 ;;
    esac
    sleep 0.1
  done
  fail "no recovery after the stall: $("$hipctl" status --bus "$bus" 2>&1 | head -2 | tr '\n' ' ')"
}
# A start-up or a first homing that failed during a stall: a fresh hip-sim and hip-firmware, so
# the plant powers up again at the seed's pose. (Without the restart, a fault's disable lets the
# unbraked joint fall onto its stops, where a current-threshold search can time out, and a homing
# that hipctl lost sight of may have ended enabled, where home is refused as busy.)
recover_restart() {
  local p
  for p in "${pids[@]}"; do kill -CONT "$p" 2>/dev/null; kill "$p" 2>/dev/null; wait "$p" 2>/dev/null; done
  pids=()
  rm -rf "$tmp/sim" "$tmp/fw.csv" "$tmp/pose.csv"; mkdir -p "$tmp/sim"
  bench_mark_zero
  bench_start
}
recover_restart_homing() {  # and waits (up to 6 s) for homing_required; a failure there fails the next try
  recover_restart
  for _ in $(seq 60); do
    "$hipctl" status --bus "$bus" 2>/dev/null | grep -q '^mode *homing_required' && return 0
    sleep 0.1
  done
}
# Before the second homing (full form, after the move) is repeated: a stall can fail hipctl home
# (no answer for --timeout s) while the sequence itself runs on and succeeds, which leaves the
# controller enabled (homing ends holding the pose) or still homing, where a second home is
# refused as busy. So: reset any fault, wait out a homing that still runs (up to the sequence's
# own limit), and disable an enabled controller, until it takes a home again.
recover_home() {
  local m
  "$hipctl" reset --bus "$bus" > /dev/null 2>&1
  for _ in $(seq 600); do
    m="$("$hipctl" status --bus "$bus" 2>/dev/null | sed -n 's/^mode *\([a-z_]*\).*/\1/p')"
    case "$m" in
      homing_required|ready) return 0 ;;
      enabled) "$hipctl" disable --bus "$bus" > /dev/null 2>&1 ;;
      fault) "$hipctl" reset --bus "$bus" > /dev/null 2>&1 ;;
    esac
    sleep 0.1
  done
  fail "no recovery after the stall: $("$hipctl" status --bus "$bus" 2>&1 | head -2 | tr '\n' ' ')"
}
recover_enabled() {  # the hold policy brings a held joint back enabled from the reset itself
  recover_reset
  for _ in $(seq 20); do
    "$hipctl" status --bus "$bus" 2>/dev/null | grep -q '^mode *enabled' && return 0
    sleep 0.1
  done
  bench_enable
}

bench_start
step "start-up" recover_restart bench_stable_mode homing_required
grep -q '^hip-firmware: zero offsets unknown (incremental encoders): homing_required' "$tmp/fw.out" ||
  fail "the firmware's start-up line does not name the incremental encoders"
out="$(timeout 10 "$hipctl" enable --bus "$bus" 2>&1)"; rc=$?
[ $rc -eq 1 ] && printf '%s\n' "$out" | grep -q 'enable: refused: ' || fail "enable before homing: exit $rc: $out"

# The controller's pose against the plant's (the pose log's last row): pose_err, the largest axis
# error in deg, and pose_q, the controller's pose (deg).
pose_error_deg() {
  local st q
  st="$("$hipctl" status --bus "$bus" 2>&1)"
  q=$(printf '%s\n' "$st" | sed -n 's/^pose q *alpha *\([-0-9.]*\) *beta *\([-0-9.]*\) *gamma *\([-0-9.]*\) deg.*/\1 \2 \3/p')
  [ -n "$q" ] || fail "no pose in the status: $st"
  pose_q="$q"
  pose_err=$(tail -1 "$tmp/pose.csv" | awk -F, -v q="$q" '{ split(q, c, " "); for (i = 1; i <= 3; i++) {
      e = c[i] - $(i + 1) * 57.29577951308232; if (e < 0) e = -e; if (e > m) m = e } printf "%.4f", m }')
}
# The bound on that error, from the mechanism, at the pose checked (deg). The controller's motor
# angle is theta_c = (n - z) c with c one encoder count (2 pi / 4096 at the link on the paper's
# rig: 4096 counts per turn, direct drive, firmware/model/default_parameters.hpp), n the count
# read now and z the zero homing found. Both carry their own quantisation. The reading is
# floor(theta / c) plus the power-up count (sim/plant/encoder.hpp): off by e_r in (-1, 0] counts.
# The found zero is the index's latched count, floor(theta_index / c) plus the same power-up
# count, minus the index's reference counts from theta = 0, floor(reference / c)
# (homing_sequence.cpp): the same floor of the same angle, so e_h = 0 with the index methods (-1,
# -2); without an index it would be the trip point's own count. So |theta_c - theta| < 1 count on
# every axis. The platform's angles follow through the Jacobian, qdot = J thetadot (`hipctl
# jacobian`, paper eq. 7, the inverse of the map from q to theta): the largest axis error is at
# most ||J(q)||_inf (the largest row sum of |J_ki|) times one count. The joint holds between the
# pose log's last row and the status read: 0.1 count more covers the hold's motion in that time.
pose_bound_deg() {  # $1: the controller's pose "alpha beta gamma" in deg
  local j
  # shellcheck disable=SC2086
  j="$("$hipctl" jacobian $1 --deg --json 2>&1)" || fail "hipctl jacobian $1: $j"
  printf '%s\n' "$j" | tr -d '[]{}":,J' | awk '{ for (k = 0; k < 3; k++) { s = 0
      for (i = 1; i <= 3; i++) { v = $(3 * k + i); s += v < 0 ? -v : v } if (s > n) n = s }
    printf "%.4f", n * 1.1 * 360 / 4096 }'
}
check_home_output() {  # $1: the method's words in the accepted line
  printf '%s\n' "$out" | grep -q "^home: accepted, $1" || fail "home: not accepted with $1: $out"
  for n in 1 2 3; do
    printf '%s\n' "$out" | grep -Eq "^axis $n: zero offset -?[0-9]+ counts \(-?[0-9.]+ rad at the link" ||
      fail "home: no offset for axis $n: $out"
  done
  printf '%s\n' "$out" | grep -Eq '^homed in [0-9]+\.[0-9]+ s ' || fail "home: no homing time: $out"
  printf '%s\n' "$out" | grep -E '^(axis|homed)'
}

step "home (configured method)" recover_restart_homing timeout 120 "$hipctl" home --bus "$bus"
check_home_output "the controller's configured method"
step "enabled after homing" recover_enabled bench_stable_mode enabled
pose_error_deg; e1=$pose_err; b1=$(pose_bound_deg "$pose_q")
echo "pose after homing with method -1: $e1 deg from the plant's (bound $b1 deg at $pose_q deg)"
awk -v a="$e1" -v b="$b1" 'BEGIN { exit !(a <= b) }' ||
  fail "the controller's pose is not the plant's after homing: $e1 deg, bound $b1 deg (method -1)"
if [ "$form" = short ]; then
  echo "ok: hipctl home, short form (method -1; $stalls step(s) repeated after a proven stall)"
  exit 0
fi
step "move after homing" recover_enabled timeout 20 "$hipctl" move --bus "$bus" --to 2,0,0 --deg --time 2
err="$(printf '%s\n' "$out" | sed -n 's/.*final error \([0-9.]*\) deg.*/\1/p')"
awk -v e="$err" 'BEGIN { exit !(e != "" && e < 0.2) }' || fail "move after homing: $out"
out="$(timeout 10 "$hipctl" home --bus "$bus" 2>&1)"; rc=$?
[ $rc -eq 1 ] && printf '%s\n' "$out" | grep -q 'home: refused: ' || fail "home while enabled: exit $rc: $out"

"$hipctl" disable --bus "$bus" > /dev/null 2>&1 || fail "disable after the move"
bench_stable_mode ready
step "home --method stop-negative-index" recover_home timeout 120 "$hipctl" home --bus "$bus" --method stop-negative-index
check_home_output "method -2 (stop-negative-index"
step "enabled after homing with -2" recover_enabled bench_stable_mode enabled
pose_error_deg; e2=$pose_err; b2=$(pose_bound_deg "$pose_q")
echo "pose after homing with method -2: $e2 deg from the plant's (bound $b2 deg at $pose_q deg)"
awk -v a="$e2" -v b="$b2" 'BEGIN { exit !(a <= b) }' ||
  fail "the controller's pose is not the plant's after homing: $e2 deg, bound $b2 deg (method -2)"
echo "ok: hipctl home (methods -1 and -2; $stalls step(s) repeated after a proven stall)"
