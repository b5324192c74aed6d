#!/usr/bin/env bash
# tests/host_tools/test_hipctl_step.sh HIPCTL HIP_FIRMWARE HIP_SIM PYTHON: `hipctl step` against
# hip-firmware and hip-sim (drives and plant in real time) over the software bus, inside
# tests/hal/run_in_netns.sh. Bad values are refused before the bus is opened (one line, exit 2);
# a step before enable is refused by the controller (exit 1); enabled, motor 2's step of 0.02 rad
# gives figures that agree with `hip-sim --lockstep --step-response 2` of the same step and
# duration (the same computation, firmware/control/step_metrics.hpp) within the differences
# measured between the two (the bench's angle is the encoder's at the capture's 0.1 mrad, the
# lockstep's the plant's true angle; the bench's cycles run on a loaded host's clock), and the
# joint is back at its held angle afterwards.
#
# The bench part (start, enable, step) is repeated on a fresh bench, at most twice, only when the
# logs prove a stall of the machine during it (bench_up.sh, bench_attempts).
set -u
hipctl="$1"; fw="$2"; sim="$3"; py="$4"
bus="udp:239.74.163.2:43187"
. "$(dirname "$0")/bench_up.sh"  # tmp, pids, cleanup at exit; fail() with logs; chrt when root

# Bad values: refused before the bus is opened (the bus named here does not exist).
bad() {  # bad WHAT ARGS...: exit 2, one line naming WHAT
  local what="$1"; shift
  out="$("$hipctl" step --bus nonsense "$@" 2>&1)"; rc=$?
  [ $rc -eq 2 ] && [ "$(printf '%s\n' "$out" | wc -l)" -eq 1 ] && printf '%s\n' "$out" | grep -q -- "$what" ||
    fail "step $*: exit $rc: $out"
}
bad --axis --axis 4
bad --axis --amplitude 0.01
bad --amplitude --axis 1 --amplitude 0.3
bad --amplitude --axis 1 --amplitude 0
bad --duration --axis 1 --duration 20
bad none.toml --axis 1 --params "$tmp/none.toml"

lock="$("$sim" --lockstep --step-response 2 --amplitude 0.02 --step-duration 0.5 --json 2>&1)" ||
  fail "hip-sim --lockstep --step-response: $lock"
printf '%s\n' "$lock" > "$tmp/lockstep.json"

# One attempt on a fresh bench (bench_attempts runs it in a subshell; fail() ends the attempt).
# The figures are compared inside it: a stall during the step spoils them as it would fail a
# watch, and is repeated the same way.
attempt() {
  bench_start
  bench_stable_ready
  out="$(timeout 20 "$hipctl" step --bus "$bus" --axis 2 2>&1)"; rc=$?
  [ $rc -eq 1 ] && printf '%s\n' "$out" | grep -q '^hipctl: error: step: refused: not allowed in the present mode' ||
    fail "step before enable: exit $rc: $out"
  bench_enable
  theta2() { "$hipctl" status --bus "$bus" 2>&1 | sed -n 's/^motors *theta1 *[-0-9.]* *theta2 *\([-0-9.]*\).*/\1/p'; }
  theta_before="$(theta2)"
  [ -n "$theta_before" ] || fail "no motor angles in the status"

  out="$(timeout 60 "$hipctl" step --bus "$bus" --axis 2 --amplitude 0.02 --duration 0.5 --json --timeout 2 2>&1)"; rc=$?
  [ $rc -eq 0 ] || fail "step: exit $rc: $out"
  printf '%s\n' "$out" > "$tmp/bench.json"
  st="$("$hipctl" status --bus "$bus" 2>&1)"
  printf '%s\n' "$st" | grep -q '^mode *enabled' || fail "not enabled after the step: $st"
  theta_after="$(theta2)"
  # Stepped back: within a few encoder counts (0.088 deg each) of where it was.
  awk -v a="$theta_before" -v b="$theta_after" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d < 0.3) }' ||
    fail "motor 2 not back at its held angle: $theta_before deg before, $theta_after deg after"
  "$py" - "$tmp/bench.json" "$tmp/lockstep.json" <<'PY' || fail "step figures against the lockstep's"
import json, sys
b = json.load(open(sys.argv[1]))
l = json.load(open(sys.argv[2]))
print("bench:   ", json.dumps(b))
print("lockstep:", json.dumps(l))
assert b["settled"] and l["settled"], (b["settled"], l["settled"])
d_rise = abs(b["rise_time_s"] - l["rise_time_s"])
d_over = abs(b["overshoot_pct"] - l["overshoot_pct"])
d_settle = abs(b["settling_time_s"] - l["settling_time_s"])
print("differences: rise %.1f ms, overshoot %.2f points, settling %.1f ms" % (1e3 * d_rise, d_over, 1e3 * d_settle))
TOL_RISE, TOL_OVER, TOL_SETTLE = 0.006, 2.0, 0.045
assert d_rise <= TOL_RISE, d_rise
assert d_over <= TOL_OVER, d_over
assert d_settle <= TOL_SETTLE, d_settle
assert abs(b["steady_state_error_rad"]) < 0.0016, b["steady_state_error_rad"]  # one encoder count
PY
}
bench_attempts "the bench step" attempt

echo "hipctl step: ok ($bench_stalls attempt(s) repeated after a proven stall)"
