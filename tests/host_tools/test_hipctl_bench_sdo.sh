#!/usr/bin/env bash
# tests/host_tools/test_hipctl_bench_sdo.sh HIPCTL EPOS_SIM: `hipctl sdo`, `config` and `dump`
# against emulated EPOS4 drives (epos-sim) over the software bus, two processes, run inside
# tests/hal/run_in_netns.sh. Checks: reads and writes with values and abort names, a timeout on a
# missing node, bad input as one line and exit 2; config dump -> restore onto a fresh drive ->
# dump gives identical text (PDO mappings included), and a fresh drive's own dump restores onto it;
# a malformed file names line and column and
# changes nothing; the monitor decodes the SDO traffic it saw.
set -u
hipctl="$1"; sim="$2"
bus="udp:239.74.163.2:43171"
tmp="$(mktemp -d)"
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null; wait "$p" 2>/dev/null; done; rm -rf "$tmp"; }
trap cleanup EXIT
fail() { echo "FAIL: $*"; exit 1; }
start_sim() {
  "$sim" --bus "$bus" --nodes 1 > "$tmp/sim.out" 2>&1 &
  sim_pid=$!; pids+=("$sim_pid")
  for _ in $(seq 50); do
    "$hipctl" sdo read --bus "$bus" 1 1000 --timeout 0.1 > /dev/null 2>&1 && return 0
    sleep 0.1
  done
  fail "epos-sim did not answer: $(cat "$tmp/sim.out")"
}
stop_sim() { kill "$sim_pid"; wait "$sim_pid" 2>/dev/null; }
expect() {  # expect RC PATTERN CMD...: exit code and a pattern in the (one-line) stderr/stdout
  local want_rc="$1" pat="$2"; shift 2
  local out rc
  out="$("$@" 2>&1)"; rc=$?
  [ "$rc" -eq "$want_rc" ] || fail "$*: exit $rc, wanted $want_rc: $out"
  printf '%s\n' "$out" | grep -Eq -- "$pat" || fail "$*: output lacks /$pat/: $out"
  if [ "$want_rc" -ne 0 ]; then
    [ "$(printf '%s\n' "$out" | wc -l)" -eq 1 ] || fail "$*: more than one line: $out"
  fi
}

start_sim
"$hipctl" dump --bus "$bus" --timeout 3 > "$tmp/monitor.txt" 2>&1 &
mon=$!; pids+=("$mon")
sleep 0.3

# sdo read / write
expect 0 '^0x1000:00 u32 131474$' "$hipctl" sdo read --bus "$bus" 1 1000
expect 0 '^0x1008:00 str EPOS4$' "$hipctl" sdo read --bus "$bus" 1 0x1008:0 --type str
expect 0 'written' "$hipctl" sdo write --bus "$bus" 1 6065 12345
expect 0 '^0x6065:00 u32 12345$' "$hipctl" sdo read --bus "$bus" 1 6065
expect 0 'written' "$hipctl" sdo write --bus "$bus" 1 605A 5 --type i16
expect 0 '^0x605A:00 i16 5$' "$hipctl" sdo read --bus "$bus" 1 605A --type i16
expect 1 'object does not exist in the object dictionary' "$hipctl" sdo read --bus "$bus" 1 7777
expect 1 'sub-index does not exist' "$hipctl" sdo read --bus "$bus" 1 3001:09
expect 1 'attempt to write a read-only object' "$hipctl" sdo write --bus "$bus" 1 1000 5 --type u32
expect 1 'no SDO answer from node 9 .* within 0.2 s' "$hipctl" sdo read --bus "$bus" 9 1000 --timeout 0.2
expect 2 "'abc' is not an integer" "$hipctl" sdo write --bus "$bus" 1 6065 abc --type u32
expect 2 'outside the u8 range' "$hipctl" sdo write --bus "$bus" 1 6065 300 --type u8
expect 2 'not a node id' "$hipctl" sdo read --bus "$bus" 200 1000
expect 2 "object 'zz'" "$hipctl" sdo read --bus "$bus" 1 zz
expect 2 'bus' "$hipctl" sdo read --bus nonsense:x 1 1000

wait "$mon"
grep -q 'SDO request to 1 upload 0x1000:00' "$tmp/monitor.txt" || fail "monitor: no upload request: $(head "$tmp/monitor.txt")"
grep -q 'SDO response from 1 upload 0x1000:00 = 131474' "$tmp/monitor.txt" || fail "monitor: no upload response"
grep -q 'SDO request to 1 download 0x6065:00 = 12345' "$tmp/monitor.txt" || fail "monitor: no download"
grep -q 'SDO response from 1 abort 0x7777:00 0x06020000 object does not exist' "$tmp/monitor.txt" || fail "monitor: no abort name"
grep -Eq '^\([0-9]{10}\.[0-9]{6}\) udp 601#' "$tmp/monitor.txt" || fail "monitor: no candump prefix"

# config: a fresh drive's own dump restores onto it (its first line is 6060 = 1, profile
# position, the EPOS4's power-up mode, which the drive must accept).
"$hipctl" config dump --bus "$bus" 1 > "$tmp/default.cfg" || fail "config dump"
grep -q '^0x6060:00 i8 1 ' "$tmp/default.cfg" || fail "fresh dump: 6060 is not 1: $(grep 6060 "$tmp/default.cfg")"
expect 0 'objects written and verified' "$hipctl" config restore --bus "$bus" 1 "$tmp/default.cfg"
"$hipctl" config dump --bus "$bus" 1 > "$tmp/default2.cfg" || fail "config dump after restoring the defaults"
diff -u "$tmp/default.cfg" "$tmp/default2.cfg" > "$tmp/d00" || fail "fresh dump -> restore -> dump differs: $(cat "$tmp/d00")"
# Then change the drive the way a commissioning session would (PDO mappings need
# pre-operational; restore does that), dump, restore onto a fresh drive, dump again.
grep -q '^0x1A02:00 u8 2 ' "$tmp/default.cfg" || fail "dump lacks the TPDO3 mapping count: $(grep 1A02 "$tmp/default.cfg")"
sed -e 's/^0x1A02:00 u8 2 /0x1A02:00 u8 1 /' -e 's/^0x1A02:01 u32 0x[0-9A-F]* /0x1A02:01 u32 0x60640020 /' \
    -e 's/^0x1A02:02 u32 0x[0-9A-F]* /0x1A02:02 u32 0x00000000 /' \
    -e 's/^0x1017:00 u16 [0-9]* /0x1017:00 u16 25 /' -e 's/^0x6060:00 i8 [-0-9]* /0x6060:00 i8 10 /' \
    -e 's/^0x3001:01 u32 [0-9]* /0x3001:01 u32 4000 /' -e 's/^0x6065:00 u32 [0-9]* /0x6065:00 u32 777 /' \
    "$tmp/default.cfg" > "$tmp/wanted.cfg"
expect 0 'objects written and verified' "$hipctl" config restore --bus "$bus" 1 "$tmp/wanted.cfg"
"$hipctl" config dump --bus "$bus" 1 > "$tmp/saved.cfg" || fail "config dump after restore"
diff <(grep -v '^#' "$tmp/wanted.cfg") <(grep -v '^#' "$tmp/saved.cfg") > "$tmp/d0" || fail "restore did not set what the file says: $(cat "$tmp/d0")"
stop_sim
start_sim  # a fresh drive, factory defaults
"$hipctl" config dump --bus "$bus" 1 > "$tmp/fresh.cfg" || fail "dump fresh"
cmp -s "$tmp/fresh.cfg" "$tmp/saved.cfg" && fail "fresh drive already equals the saved one (test is void)"
expect 0 'objects written and verified' "$hipctl" config restore --bus "$bus" 1 "$tmp/saved.cfg"
"$hipctl" config dump --bus "$bus" 1 > "$tmp/again.cfg" || fail "dump after restore"
diff -u "$tmp/saved.cfg" "$tmp/again.cfg" > "$tmp/d1" || fail "dump -> restore -> dump differs: $(cat "$tmp/d1")"

# malformed files: line and column named, nothing written.
printf '0x6065:00 u32 1\n# comment\n0x6065:00 u32 99x\n' > "$tmp/bad1.cfg"
expect 2 'bad1.cfg:3:15: value' "$hipctl" config restore --bus "$bus" 1 "$tmp/bad1.cfg"
printf '0x6065:00 u99 1\n' > "$tmp/bad2.cfg"
expect 2 "bad2.cfg:1:11: type 'u99'" "$hipctl" config restore --bus "$bus" 1 "$tmp/bad2.cfg"
printf '0x6065:00 u32\n' > "$tmp/bad3.cfg"
expect 2 'bad3.cfg:1:14: expected' "$hipctl" config restore --bus "$bus" 1 "$tmp/bad3.cfg"
expect 0 '^0x6065:00 u32 777$' "$hipctl" sdo read --bus "$bus" 1 6065
# a write the drive refuses stops the restore with the abort name
printf '0x1000:00 u32 5\n' > "$tmp/ro.cfg"
expect 1 'attempt to write a read-only object' "$hipctl" config restore --bus "$bus" 1 "$tmp/ro.cfg"
echo "hipctl sdo/config/dump against epos-sim: ok"
