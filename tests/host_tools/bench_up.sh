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
bench_cleanup() {
  declare -F bench_on_exit > /dev/null && bench_on_exit
  # SIGCONT first: a stopped process (a test's SIGSTOP) takes SIGTERM only once it runs again.
  for p in "${pids[@]}"; do kill -CONT "$p" 2>/dev/null; kill "$p" 2>/dev/null; wait "$p" 2>/dev/null; done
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
# incremental encoders of the paper's rig is homing_required, node_config.hpp). The drives watch
# the controller's heartbeat for 50 ms instead of the default 15: these tests are about what the
# operator's commands do, and on a shared machine a 15-30 ms stall of either process is common
# and would trip the drives (drive_lost_enable). The master-loss tests, which are about that
# watch, keep the default (test_hipctl_bench_restart.sh and runner.two_process_master_*).
fw_opts=(--assume-home-pose --drive-consumer-ms 50)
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
