#!/usr/bin/env bash
# tests/runner/check_lockstep_log.sh HIP_SIM PYTHON CHECKER: the candump log of hip-sim's lockstep
# run (closed_loop_bus.log, every frame of the paper run: more than 70000) reads back exactly in
# python-can and through can-utils' log2asc (tests/hal/check_candump_log.py), and starts at the
# runner's stated epoch, 1 s.
set -eu
sim="$1"; py="$2"; checker="$3"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
"$sim" --lockstep --trajectory paper --out "$tmp" > "$tmp/out.txt"
head -1 "$tmp/closed_loop_bus.log" | grep -Eq '^\(1\.0000[0-9]{2}\) vcan0 ' ||
  { echo "FAIL: the log does not start at 1 s: $(head -1 "$tmp/closed_loop_bus.log")"; exit 1; }
"$py" "$checker" "$tmp/closed_loop_bus.log" 70000
