# tests/host_tools/bench_up.sh: sourced by the hipctl bench tests against the firmware. Starts
# hip-sim (three emulated EPOS4 drives and the Simbody plant of the mechanism, in real time) and
# hip-firmware on the software bus (under SCHED_FIFO via chrt when root, with the software bus's
# feedback tolerance, firmware/app/node_config.hpp), waits until the controller reports `ready`
# five times in a row and enables it. A fault at start-up (configuring, ready, enable) is a
# failure, printed with both processes' logs: it is what a start-up regression looks like, so it
# is neither reset away nor skipped.
# Needs: hipctl fw sim bus set. Defines tmp (a fresh directory, removed at exit), pids (every
# process in it is killed at exit; bench_start adds hip-sim's and hip-firmware's) and fail().
# A test that has more to undo at exit defines bench_on_exit, which runs first.
tmp="$(mktemp -d)"
pids=()
bench_stop() {
  declare -F bench_on_exit > /dev/null && bench_on_exit
  # SIGCONT first: a stopped process (a test's SIGSTOP) takes SIGTERM only once it runs again.
  for p in "${pids[@]}"; do kill -CONT "$p" 2>/dev/null; kill "$p" 2>/dev/null; wait "$p" 2>/dev/null; done
}
bench_cleanup() {
  bench_stop
  rm -rf "$tmp"
}
trap bench_cleanup EXIT
fail() {
  echo "FAIL: $*"
  echo "--- hip-firmware:"; cat "$tmp/fw.out" 2>/dev/null
  echo "--- hip-sim:"; tail -40 "$tmp/sim.out" 2>/dev/null
  exit 1
}
rt=()
if [ "$(id -u)" -eq 0 ]; then
  command -v chrt > /dev/null || fail "'chrt' not found (Debian package util-linux)"
  # SCHED_FIFO where the machine grants it (a container may not): probed, not assumed.
  chrt -f 70 true 2>/dev/null && rt=(chrt -f 70)
fi
# hip-sim's plant powers up at the home pose: the firmware is told so (its default with the
# incremental encoders of the paper's rig is homing_required, node_config.hpp). These tests are
# about what the operator's commands do, and this VM freezes a vCPU, and with it one of the
# processes, for about 100 ms now and then (several times a minute while the machine is loaded):
# so the watches a freeze would trip are lengthened. The drives hold by themselves 200 ms after
# the controller's last heartbeat instead of 15 (drive_lost_enable), the controller gives a drive's
# heartbeat 200 ms instead of 50 (drive_heartbeat_lost) and its TPDOs 200 cycles instead of the
# software bus's 10 (feedback_missing). The firmware's start-up lines say so. The
# master-loss tests, which are about those watches, keep the defaults
# (test_hipctl_bench_restart.sh and runner.two_process_master_*).
fw_opts=(--assume-home-pose --drive-consumer-ms 200 --drive-heartbeat-timeout-ms 200 --missing-tpdo-cycles 200)
sim_opts=()

bench_start() {
  "${rt[@]}" "$sim" --bus "$bus" "${sim_opts[@]}" > "$tmp/sim.out" 2>&1 & pids+=($!)
  sleep 0.3
  "${rt[@]}" "$fw" --bus "$bus" "${fw_opts[@]}" > "$tmp/fw.out" 2>&1 & pids+=($!)
}

bench_faults() { grep -c '^hip-firmware: fault ' "$tmp/fw.out"; }

# Waits (up to 6 s) for a controller that reports `ready` five times in a row; fails when a fault
# latches meanwhile (a new fault line in the firmware's log) or ready never comes.
bench_stable_ready() { bench_stable_mode ready; }

# Waits (up to 6 s) for MODE in five status reads in a row; a new fault fails.
bench_stable_mode() {
  local stable=0 out before
  before=$(bench_faults)
  for _ in $(seq 60); do
    [ "$(bench_faults)" -gt "$before" ] &&
      fail "the controller faulted at start-up: $(grep '^hip-firmware: fault ' "$tmp/fw.out" | tail -1)"
    out="$("$hipctl" status --bus "$bus" 2>&1)"
    if printf '%s\n' "$out" | grep -q "^mode *$1"; then stable=$((stable + 1)); else stable=0; fi
    [ $stable -ge 5 ] && return 0
    sleep 0.1
  done
  fail "the controller did not become $1 within 6 s; last status: $(printf '%s' "$out" | head -2 | tr '\n' ' ')"
}

# Enables the controller and waits (up to 5 s) for `enabled`; a refusal or a fault fails.
bench_enable() {
  local out before
  before=$(bench_faults)
  out="$(timeout 10 "$hipctl" enable --bus "$bus" 2>&1)" || fail "enable: $out"
  for _ in $(seq 50); do
    [ "$(bench_faults)" -gt "$before" ] &&
      fail "the controller faulted while enabling: $(grep '^hip-firmware: fault ' "$tmp/fw.out" | tail -1)"
    "$hipctl" status --bus "$bus" 2>/dev/null | grep -q '^mode *enabled' && return 0
    sleep 0.1
  done
  fail "enable accepted, but the controller never reported enabled: $("$hipctl" status --bus "$bus" 2>&1 | head -3 | tr '\n' ' ')"
}

# Stall proof. A stall of this VM's scheduler (a SCHED_FIFO process that does not run for up to
# 100 ms while the machine is loaded, README "Faults per hour on a loaded host") can fail a bench
# step as a real loss of the master would: a supervision trips, a timed move takes longer, a
# capture's cycles spread. A failed step may be repeated only when the logs prove such a stall: a
# gap over BENCH_STALL_MS between consecutive cycles of the firmware's telemetry, or between
# consecutive frames hip-sim handled once the firmware's SYNCs run (one every 1 ms): ten periods,
# the software bus's default feedback tolerance, less the one period a gap can straddle. A failure
# without such a gap fails at once, with both logs.
BENCH_STALL_MS=9
fw_mark=0; sim_mark=0
# bench_logs: the logs the proof reads (the firmware's telemetry, hip-sim's bus log), for the
# next bench_start.
bench_logs() {
  rm -rf "$tmp/sim" "$tmp/fw.csv"; mkdir -p "$tmp/sim"
  sim_opts+=(--out "$tmp/sim")
  fw_opts+=(--telemetry "$tmp/fw.csv")
  bench_mark_zero
}
bench_mark_zero() { fw_mark=0; sim_mark=0; }
# bench_mark: the proof's window starts now (the logs' line counts).
bench_mark() {
  fw_mark=$(cat "$tmp/fw.csv" 2> /dev/null | wc -l)
  sim_mark=$(cat "$tmp/sim/bus.log" 2> /dev/null | wc -l)
}
# bench_longest_gap: the longest gap since bench_mark, as "G ms in the firmware|hip-sim".
bench_longest_gap() {
  sleep 0.2  # a running process's logs reach the disk at least every 50 ms
  local a b
  a=$(tail -n +"$((fw_mark + 1))" "$tmp/fw.csv" 2> /dev/null |
      awk -F, '$NF ~ /^[0-9]+$/ { t = $NF; if (n++ && t - p > g) g = t - p; p = t } END { printf "%.1f", g / 1e6 }')
  b=$(tail -n +"$((sim_mark + 1))" "$tmp/sim/bus.log" 2> /dev/null |
      awk '/ 080#/ { s = 1 } s { t = substr($1, 2, length($1) - 2); if (n++ && t - p > g) g = t - p; p = t }
           END { printf "%.1f", g * 1e3 }')
  awk -v a="$a" -v b="$b" 'BEGIN { printf "%s", (a > b ? a " ms in the firmware" : b " ms in hip-sim") }'
}
bench_is_stall() { awk -v g="${1%% *}" -v s="$BENCH_STALL_MS" 'BEGIN { exit !(g > s) }'; }

bench_stalls=0
# bench_attempts NAME FN: runs FN (which calls bench_start and asserts; its fail() ends the
# attempt) on a fresh bench with the proof's logs, in a subshell that stops its processes at its
# end; repeated on a fresh bench, at most twice, only when it failed during a proven stall. What
# FN prints is printed once it passed; a failure prints the last attempt's output and fails.
bench_attempts() {
  local name=$1 fn=$2 try gap
  for try in 1 2 3; do
    (trap bench_stop EXIT; pids=(); bench_logs; "$fn") > "$tmp/attempt.out" 2>&1 && {
      cat "$tmp/attempt.out"; return 0; }
    bench_mark_zero; gap=$(bench_longest_gap)
    if ! bench_is_stall "$gap"; then
      cat "$tmp/attempt.out"; echo "FAIL: $name (longest gap $gap: not a stall)"; exit 1
    fi
    bench_stalls=$((bench_stalls + 1))
    echo "environment: $name failed during a scheduler stall of $gap (attempt $try): $(grep -m1 '^FAIL' "$tmp/attempt.out")"
  done
  cat "$tmp/attempt.out"; echo "FAIL: $name: three attempts, each during a stall"; exit 1
}
