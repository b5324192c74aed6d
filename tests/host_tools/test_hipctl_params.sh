#!/usr/bin/env bash
# tests/host_tools/test_hipctl_params.sh HIPCTL HIP_FIRMWARE SOURCE_DIR: the rig's parameter file
# through the bus into hip-firmware's parameter store (--param-store FILE, the Linux stand-in for
# the MCU's flash) and back, inside tests/hal/run_in_netns.sh. No drives: the controller stays in
# configuring, a mode that cannot move, where uploads are accepted. Asserts: a bad file is bad
# input before the bus is touched; upload stores; read returns the same parameter set (hipctl
# size gives the same figures for both files); the next start of hip-firmware says the record is
# in use; a corrupted store file is refused at the next start (motion locked, one log line); erase
# empties it; a store file of the wrong size is bad input.
set -u
hipctl="$1"; fw="$2"; src="$3"
bus="udp:239.74.163.2:43177"
. "$(dirname "$0")/firmware_alone.sh"  # tmp, fail(), start_fw, stop_fw, cleanup at exit

printf '[distal_2]\nmass = -1\n' > "$tmp/bad.toml"
out="$("$hipctl" params upload "$tmp/bad.toml" --bus nonsense 2>&1)"; rc=$?
[ $rc -eq 2 ] && [ "$out" = "hipctl: error: $tmp/bad.toml: distal_2.mass: must be positive (got -1.0)" ] ||
  fail "bad file: exit $rc: $out"

start_fw
grep -q '^hip-firmware: params: no record stored, compiled-in defaults$' "$tmp/fw.log" || fail "first boot line"
out="$(timeout 20 "$hipctl" params read --bus "$bus" --timeout 5 2>&1)"; rc=$?
[ $rc -eq 1 ] && printf '%s\n' "$out" | grep -q 'params read: refused: .*no record stored' || fail "read empty: exit $rc: $out"
out="$(timeout 20 "$hipctl" params upload "$src/config/leg_payload.toml" --bus "$bus" --timeout 5 2>&1)" || fail "upload: $out"
printf '%s\n' "$out" | grep -Eq 'stored \(1272 bytes, record version 2, CRC 0x[0-9A-F]{8}\); the controller uses it from its next boot' ||
  fail "upload: $out"
out="$(timeout 20 "$hipctl" params read --bus "$bus" --timeout 5 --out "$tmp/back.toml" 2>&1)" || fail "read: $out"
printf '%s\n' "$out" | grep -q "params read: 1272 bytes, record version 2, written to $tmp/back.toml" || fail "read: $out"
stop_fw
a="$("$hipctl" size --params "$src/config/leg_payload.toml" 2>&1)" || fail "size original: $a"
b="$("$hipctl" size --params "$tmp/back.toml" 2>&1)" || fail "size read back: $b"
[ "$a" = "$b" ] || fail "the read-back file sizes differently: $(diff <(echo "$a") <(echo "$b"))"

start_fw
grep -q '^hip-firmware: params: record 1 (slot 0) in use$' "$tmp/fw.log" || fail "second boot line"
stop_fw

# One flipped bit inside the record (slot 0, past the 16-byte slot header and the record's header).
python3 -c "
import sys
p = sys.argv[1]; b = bytearray(open(p, 'rb').read()); b[16 + 16 + 100] ^= 0x08; open(p, 'wb').write(b)" "$tmp/store.bin"
start_fw
grep -q '^hip-firmware: params: record 1 (slot 0) refused: CRC mismatch (corrupt record); motion locked' "$tmp/fw.log" ||
  fail "corrupt record at boot"
out="$(timeout 20 "$hipctl" params read --bus "$bus" --timeout 5 2>&1)"; rc=$?
[ $rc -eq 1 ] && printf '%s\n' "$out" | grep -q 'the stored record (1272 bytes) is refused: CRC mismatch' || fail "read corrupt: exit $rc: $out"
out="$(timeout 20 "$hipctl" params erase --bus "$bus" --timeout 5 2>&1)" || fail "erase: $out"
stop_fw
start_fw
grep -q '^hip-firmware: params: no record stored, compiled-in defaults$' "$tmp/fw.log" || fail "boot after erase"
stop_fw

head -c 100 /dev/zero > "$tmp/short.bin"
out="$("$fw" --bus "$bus" --param-store "$tmp/short.bin" 2>&1)"; rc=$?
[ $rc -eq 2 ] && [ "$out" = "hip-firmware: --param-store $tmp/short.bin: 100 bytes, a parameter store has 32768" ] ||
  fail "short store file: exit $rc: $out"
echo "params: upload, read back, next boot, corrupt record, erase: ok"
