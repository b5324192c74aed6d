#!/usr/bin/env bash
# tests/app/check_firmware_cli.sh HIP_FIRMWARE: bad arguments give one line on stderr and exit 2.
set -u
fw=$1
fails=0
expect() {  # expect CODE PATTERN ARGS...
  local code=$1 pattern=$2; shift 2
  local err rc
  err=$("$fw" "$@" 2>&1 >/dev/null); rc=$?
  local nlines; nlines=$(printf '%s\n' "$err" | wc -l)
  if [ "$rc" -ne "$code" ] || ! printf '%s' "$err" | grep -q -- "$pattern" || [ "$nlines" -ne 1 ]; then
    echo "FAIL: hip-firmware $* -> rc $rc (want $code), stderr: $err"; fails=$((fails + 1))
  else
    echo "ok: hip-firmware $* -> $rc: $err"
  fi
}
expect 2 "bus" --bus nosuchbus:x
expect 2 "bus" --duration 1
expect 2 "trajectory" --bus virtual:cli --trajectory circle
expect 2 "duration" --bus virtual:cli --duration -1
expect 2 "nope.toml" --bus virtual:cli --config /nonexistent/nope.toml
expect 2 "duration" --bus virtual:cli --duration abc
expect 2 "missing-tpdo-cycles" --bus virtual:cli --missing-tpdo-cycles 99
expect 2 "collect-offset-us" --bus virtual:cli --collect-offset-us 990
expect 2 "drive-consumer-ms" --bus virtual:cli --drive-consumer-ms 5
expect 2 "drive-consumer-ms" --bus virtual:cli --drive-consumer-ms 1001
expect 2 "drive-heartbeat-timeout-ms" --bus virtual:cli --drive-heartbeat-timeout-ms 10
expect 2 "drive-heartbeat-timeout-ms" --bus virtual:cli --drive-heartbeat-timeout-ms 1001
expect 2 "outside 1..200 (at most the 200 ms" --bus virtual:cli --drive-heartbeat-timeout-ms 200 --missing-tpdo-cycles 201
expect 2 "assume-home-pose" --bus virtual:cli --uncalibrated --assume-home-pose
exit $fails
