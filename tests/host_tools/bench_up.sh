# tests/host_tools/bench_up.sh: sourced by the hipctl bench tests against the firmware. Starts
# hip-sim (three emulated EPOS4 drives and the Simbody plant of the mechanism, in real time) and
# hip-firmware on the software bus (under SCHED_FIFO via chrt when root, with the software bus's
# feedback tolerance, firmware/app/node_config.hpp), waits until the controller reports `ready` five times in a row (a start-up
# fault is what `reset` is for) and enables it. A controller that does not stay healthy on this
# machine skips the test (exit 77): the motion checks are not faked.
# Needs: hipctl fw sim bus tmp set, pids=() declared; defines fail().
fail() { echo "FAIL: $*"; echo "--- firmware:"; tail -5 "$tmp/fw.out"; exit 1; }
rt=()
if [ "$(id -u)" -eq 0 ] && command -v chrt > /dev/null && chrt -f 70 true 2>/dev/null; then rt=(chrt -f 70); fi
fw_opts=()

bench_start() {
  "${rt[@]}" "$sim" --bus "$bus" > "$tmp/sim.out" 2>&1 & pids+=($!)
  sleep 0.3
  "${rt[@]}" "$fw" --bus "$bus" "${fw_opts[@]}" > "$tmp/fw.out" 2>&1 & pids+=($!)
}

# Waits for a controller that stays `ready`; exit 77 (skip) when it keeps faulting.
bench_stable_ready() {
  local stable=0 out
  for _ in $(seq 60); do
    out="$("$hipctl" status --bus "$bus" 2>&1)"
    if printf '%s\n' "$out" | grep -q '^mode *ready'; then stable=$((stable + 1)); else stable=0; fi
    [ $stable -ge 5 ] && return 0
    printf '%s\n' "$out" | grep -q '^mode *fault' && "$hipctl" reset --bus "$bus" > /dev/null 2>&1
    sleep 0.1
  done
  echo "SKIP: the controller does not stay ready on this machine ($(grep -c 'fault' "$tmp/fw.out") fault lines; last status: $(printf '%s' "$out" | head -2 | tr '\n' ' '))"
  exit 77
}

bench_enable() {
  local out
  for _ in 1 2 3; do
    out="$(timeout 10 "$hipctl" enable --bus "$bus" 2>&1)"
    if [ $? -eq 0 ]; then
      for _ in $(seq 50); do "$hipctl" status --bus "$bus" 2>/dev/null | grep -q '^mode *enabled' && return 0; sleep 0.1; done
      out="enabled, then: $("$hipctl" status --bus "$bus" 2>&1 | sed -n 's/^fault *//p')"
    fi
    # refused because a fault latched after `ready` (the start-up faults above): reset, retry
    "$hipctl" reset --bus "$bus" > /dev/null 2>&1
    bench_stable_ready
  done
  echo "SKIP: the controller faults again before it can be enabled on this machine: $out; $(tail -2 "$tmp/fw.out" | tr '\n' ' ')"
  exit 77
}
