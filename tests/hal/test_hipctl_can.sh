#!/usr/bin/env bash
# tests/hal/test_hipctl_can.sh HIPCTL PYTHON: `hipctl can send` / `can dump` over the software bus
# (run inside run_in_netns.sh). Checks that dump prints candump log lines for what send sent,
# that can-utils' log2asc and python-can's candump-log reader both read the dump, that bad
# input gives one line and exit 2, and that --count with --timeout fails when frames are missing.
set -u
hipctl="$1"; py="$2"
bus="udp:239.74.163.2:43125"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$hipctl" can dump "$bus" --count 4 --timeout 20 > "$tmp/dump.log" 2> "$tmp/dump.err" &
dump=$!
sleep 0.5  # dump has joined the group
for f in 123#DEADBEEF 1F334455#00 123#R 7FF#11.22.33.44.55.66.77.88; do
  "$hipctl" can send "$bus" "$f" || fail "send $f"
done
wait $dump || fail "dump exited $? ($(cat "$tmp/dump.err"))"
cut -d' ' -f2- "$tmp/dump.log" > "$tmp/frames"
printf 'udp 123#DEADBEEF\nudp 1F334455#00\nudp 123#R\nudp 7FF#1122334455667788\n' > "$tmp/want"
diff -u "$tmp/want" "$tmp/frames" || fail "dump output differs"
grep -Eq '^\([0-9]{10}\.[0-9]{6}\) ' "$tmp/dump.log" || fail "no candump timestamps"

command -v log2asc >/dev/null || fail "'log2asc' not found (Debian package can-utils: run scripts/setup)"
log2asc -I "$tmp/dump.log" udp > "$tmp/asc" 2>&1 || fail "log2asc rejected the dump"
grep -q '123 *Rx *d 4 DE AD BE EF' "$tmp/asc" || fail "log2asc did not read the frames: $(cat "$tmp/asc")"
"$py" - "$tmp/dump.log" <<'PY' || fail "python-can could not read the dump"
import sys, can
msgs = list(can.CanutilsLogReader(sys.argv[1]))
assert [m.arbitration_id for m in msgs] == [0x123, 0x1F334455, 0x123, 0x7FF], msgs
assert msgs[0].data == bytes.fromhex("DEADBEEF") and msgs[1].is_extended_id and msgs[2].is_remote_frame
PY

out="$("$hipctl" can send "$bus" 123#XY 2>&1)"; rc=$?
[ $rc -eq 2 ] || fail "bad frame: exit $rc"
[ "$(printf '%s\n' "$out" | wc -l)" -eq 1 ] || fail "bad frame: more than one line: $out"
out="$("$hipctl" can dump nonsense 2>&1)"; rc=$?
[ $rc -eq 2 ] || fail "bad bus: exit $rc ($out)"
"$hipctl" can dump "$bus" --count 1 --timeout 0.2 > /dev/null 2>&1; rc=$?
[ $rc -eq 1 ] || fail "count not reached should exit 1, got $rc"
echo "hipctl can send/dump: ok"
