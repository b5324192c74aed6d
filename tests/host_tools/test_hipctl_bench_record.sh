#!/usr/bin/env bash
# tests/host_tools/test_hipctl_bench_record.sh HIPCTL PYTHON: `hipctl dump`, `record` and `plot`
# over the software bus with frames sent by `hipctl can send` (a stand-in controller), and the
# controller commands' bad input (run inside tests/hal/run_in_netns.sh): the monitor decodes
# NMT/SYNC/EMCY/heartbeat/PDO/host protocol; the recording's bus.log is read by python-can's
# CanutilsLogReader and log2asc exactly (also a 4000-frame burst from two senders, stamps never
# going back) and its telemetry.csv holds the decoded physical values; plot writes a PNG;
# an unreachable controller is a one-line timeout (exit 1, not a hang); an unknown bus, a pose out
# of range and a malformed trajectory file (line and column) are one line and exit 2; a controller
# with another wire map version (or none) is refused before any command (exit 1, one line).
set -u
hipctl="$1"; py="$2"
bus="udp:239.74.163.2:43173"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
expect() {
  local want_rc="$1" pat="$2"; shift 2
  local out rc
  out="$(timeout 10 "$@" 2>&1)"; rc=$?
  [ "$rc" -eq "$want_rc" ] || fail "$*: exit $rc, wanted $want_rc: $out"
  printf '%s\n' "$out" | grep -Eq -- "$pat" || fail "$*: output lacks /$pat/: $out"
  if [ "$want_rc" -ne 0 ]; then
    [ "$(printf '%s\n' "$out" | wc -l)" -eq 1 ] || fail "$*: more than one line: $out"
  fi
}

"$hipctl" dump --bus "$bus" --count 9 --timeout 10 > "$tmp/mon.txt" 2>&1 &
mon=$!
# --timeout 0: the status frames below are sent by hand, no controller keeps them coming
"$hipctl" record --bus "$bus" --out "$tmp/rec" --for 2.5 --timeout 0 > "$tmp/rec.out" 2>&1 &
rec=$!
sleep 0.5
# alpha 0.1 rad, beta 0.2, gamma -0.05, tracking error 0.01 rad; theta 0.3/0.4/0.5 then +0.01 after 0.1 s
frames=(000#0100 080# 081#1023010000000000 701#05 181#E8030000 282#3702
        6A3#B80BA00F881300000 6A2#E803D0070CFEE803 6A4#E803D00730F8D202)
frames[6]=6A3#B80BA00F88130000
for f in "${frames[@]}"; do "$hipctl" can send "$bus" "$f" || fail "send $f"; done
sleep 0.1
"$hipctl" can send "$bus" 6A3#DE0BC60FAE130000 || fail "send theta 2"
"$hipctl" can send "$bus" 6A2#E803D0070CFEE803 || fail "send pose 2"
wait $mon || fail "dump: $(cat "$tmp/mon.txt")"
for pat in 'NMT start all nodes' 'SYNC$' 'EMCY 1 0x2310 overcurrent' 'heartbeat 1 operational' \
           'TPDO1 1 position=1000 counts' 'TPDO2 2 statusword=0x0237 \(operation enabled\)' \
           'StatusTheta theta1=0.3 rad theta2=0.4 rad theta3=0.5 rad' \
           'StatusPose alpha=0.1 rad beta=0.2 rad gamma=-0.05 rad tracking_error=0.01 rad' \
           'StatusTorque torque1=0.1 N.m torque2=0.2 N.m torque3=-0.2 N.m bus_load=72.2 %'; do
  grep -Eq "$pat" "$tmp/mon.txt" || fail "monitor lacks /$pat/: $(cat "$tmp/mon.txt")"
done
wait $rec || fail "record: $(cat "$tmp/rec.out")"
grep -q 'recorded 11 frames' "$tmp/rec.out" || fail "record: $(cat "$tmp/rec.out")"
"$py" - "$tmp/rec" <<'PY' || fail "recording check"
import csv, sys, can
d = sys.argv[1]
msgs = list(can.CanutilsLogReader(d + "/bus.log"))
assert len(msgs) == 11, msgs
assert msgs[2].arbitration_id == 0x081 and msgs[2].data == bytes.fromhex("1023010000000000"), msgs[2]
rows = list(csv.DictReader(open(d + "/telemetry.csv")))
assert len(rows) == 2, rows
r = rows[1]
assert abs(float(r["alpha"]) - 0.1) < 1e-9 and abs(float(r["gamma"]) + 0.05) < 1e-9, r
assert abs(float(r["theta1"]) - 0.3038) < 1e-9 and abs(float(r["torque3"]) + 0.2) < 1e-9, r
# 0.0038 rad in about 0.1 s (two processes started in turn: 0.05 .. 0.5 s)
assert 0.0076 < float(r["dtheta1"]) < 0.076, r
PY
"$py" "$(dirname "$0")/../hal/check_candump_log.py" "$tmp/rec/bus.log" 11 || fail "recording's bus.log does not read back"
# Two python-can senders at once, 2000 frames each in bursts of 10 (a socket buffer's worth may be
# lost to a stalled recorder on a loaded machine, so at least 2000 are asked for): the recording's
# stamps never go back, and every frame reads back exactly in python-can and through log2asc.
"$hipctl" record --bus "$bus" --out "$tmp/burst" --for 4 > "$tmp/burst.out" 2>&1 &
rec=$!
sleep 0.5
senders=()
for s in 1 2; do
  "$py" - "$s" <<'PY' &
import sys, time, can
s = int(sys.argv[1])
bus = can.Bus(interface="udp_multicast", channel="239.74.163.2", port=43173, hop_limit=0)
for k in range(2000):
    bus.send(can.Message(arbitration_id=0x100 + s, data=k.to_bytes(2, "little") + bytes([s]), is_extended_id=False))
    if k % 10 == 9:
        time.sleep(0.001)
bus.shutdown()
PY
  senders+=($!)
done
for p in "${senders[@]}"; do wait "$p" || fail "python-can sender"; done
wait $rec || fail "record burst: $(cat "$tmp/burst.out")"
cat "$tmp/burst.out"
"$py" "$(dirname "$0")/../hal/check_candump_log.py" "$tmp/burst/bus.log" 2000 || fail "the burst's bus.log does not read back"
expect 0 'telemetry.png' "$hipctl" plot "$tmp/rec" --png
[ -s "$tmp/rec/telemetry.png" ] || fail "no PNG"
expect 2 'no telemetry.csv' "$hipctl" plot "$tmp" --png

# controller commands with no controller on the bus: a timeout, not a hang
expect 1 '^hipctl: error: status: no answer from the controller on udp:239.74.163.2:43173 within 0.5 s$' "$hipctl" status --bus "$bus"
expect 1 '^hipctl: error: enable: no answer from the controller on .* within 0.5 s$' "$hipctl" enable --bus "$bus"
expect 1 'emergency stop: no answer from the controller' "$hipctl" estop --bus "$bus"
expect 1 'move: no answer from the controller' "$hipctl" move --bus "$bus" --to 0.1,0,0
expect 1 'run trajectory: no answer' "$hipctl" run --bus "$bus" paper
expect 1 'status: no answer' "$hipctl" jog --bus "$bus" --motor 2 --velocity 0.2 --for 1.5
# bad input
expect 2 '^hipctl: error: .*nonsense' "$hipctl" status --bus nonsense:x
expect 2 'outside the protocol' "$hipctl" move --bus "$bus" --to 200,0,0 --deg
expect 2 'in 0.001 s steps' "$hipctl" move --bus "$bus" --to 0.1,0,0 --time 0.5555
expect 2 'expected 0 .shortest. or up to 65.535 s' "$hipctl" move --bus "$bus" --to 0.1,0,0 --time 70
expect 1 'move duration: no answer from the controller' "$hipctl" move --bus "$bus" --to 0.1,0,0 --time 2
expect 1 'move: no answer from the controller' "$hipctl" move --bus "$bus" --to 0.1,0,0
expect 2 'needs a terminal' "$hipctl" jog --bus "$bus"
expect 2 'velocity is required' "$hipctl" jog --bus "$bus" --motor 1
expect 2 "expected 3 values" "$hipctl" move --bus "$bus" --to 0.1,0
expect 2 "--axis 'delta'" "$hipctl" jog --bus "$bus" --axis delta --velocity 0.1 --for 2
printf 't,alpha,beta,gamma\n0,0,0,0\n0.5,0.1,0.x,0\n' > "$tmp/bad.csv"
expect 2 "bad.csv:3:9: beta '0.x' is not a number" "$hipctl" run --bus "$bus" "$tmp/bad.csv"
printf '0,0,0,0\n0.5,0.1,0,0\n1.0,0.1,0,1.2\n' > "$tmp/ws.csv"
expect 2 '^hipctl: error: .*ws.csv:3:11: gamma 68.75 deg is outside the workspace -60..45 deg$' "$hipctl" run --bus "$bus" "$tmp/ws.csv"
printf '0,0,0,0\n0.5,0.1,0,0\n0.5,0.1,0,0\n' > "$tmp/time.csv"
expect 2 'time.csv:3:1: time 0.5 s does not increase' "$hipctl" run --bus "$bus" "$tmp/time.csv"
awk 'BEGIN { for (k = 0; k < 1100; ++k) printf "%g,0,0,0\n", k * 0.01 }' > "$tmp/long.csv"
expect 2 'long.csv:1025: row 1025: the controller.s trajectory table holds 1024 rows' "$hipctl" run --bus "$bus" "$tmp/long.csv"
printf 't,alpha,beta,gamma\n0,0,0,0\n0.5,0.1,0,0\n1,0.1,0.1,0\n' > "$tmp/ok.csv"
expect 1 'table upload begin: no answer from the controller' "$hipctl" run --bus "$bus" "$tmp/ok.csv"

# The wire map version: a stand-in controller whose StatusLink says wire map 1 is refused before
# any command is sent, and one that sends status but no StatusLink is named as the older protocol.
stand_in() {  # FRAME: sent every 20 ms for 3 s
  for k in $(seq 150); do "$hipctl" can send "$bus" "$1" || exit 1; sleep 0.02; done
}
stand_in 6AE#0100000000000000 &
sender=$!
sleep 0.3
expect 1 '^hipctl: error: the controller on .* speaks host protocol wire map 1, this hipctl wire map 3; use the hipctl built with its firmware$' "$hipctl" enable --bus "$bus"
kill "$sender" 2>/dev/null; wait "$sender" 2>/dev/null
stand_in 6A1#0200000000000000 &
sender=$!
sleep 0.3
expect 1 'sends no StatusLink: it speaks an older host protocol .wire map 1. than this hipctl .wire map 3.' "$hipctl" enable --bus "$bus"
kill "$sender" 2>/dev/null; wait "$sender" 2>/dev/null
echo "hipctl dump/record/plot, controller bad input and the wire map check: ok"
