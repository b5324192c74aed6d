#!/usr/bin/env bash
# tests/host_tools/test_hipctl_gains.sh HIPCTL HIP_FIRMWARE: `hipctl gains get|set` against
# hip-firmware over the software bus (inside tests/hal/run_in_netns.sh), and the [gains] table
# through `hipctl params upload` into its parameter store, in force at the next start. No drives:
# the controller stays in configuring, a mode in which the gains may change. Asserts: the default
# gains read back (the 8 Hz derivation); a kp of 0 is bad input naming the value and the holding
# gain's range, and nothing changes; a valid set reads back; the printed [gains] table uploads and
# is what the next boot runs with; a [gains] table with a kp below the holding gain is refused as a
# file before the bus is touched.
set -u
hipctl="$1"; fw="$2"
bus="udp:239.74.163.2:43179"
. "$(dirname "$0")/firmware_alone.sh"  # tmp, fail(), start_fw, stop_fw, cleanup at exit

start_fw
out="$(timeout 20 "$hipctl" gains get --bus "$bus" --timeout 5 2>&1)"; rc=$?
[ $rc -eq 0 ] || fail "get: exit $rc: $out"
printf '%s\n' "$out" | grep -q '^motor 2: kp 18.4685 N m/rad, ki 116.041 N m/(rad s), kd 0.661355 N m s/rad, derivative-cutoff 48 Hz$' ||
  fail "get defaults: $out"
printf '%s\n' "$out" | grep -q '^feedforward: on$' || fail "get feedforward: $out"

out="$(timeout 20 "$hipctl" gains set --axis 2 --kp 0 --bus "$bus" --timeout 5 2>&1)"; rc=$?
[ $rc -eq 2 ] && printf '%s\n' "$out" |
  grep -q '^hipctl: error: gains set: --kp 0 for motor 2 is outside the controller.s range 3.68[0-9]*\.\.721.4[0-9]* N m/rad (the lower bound is the holding gain' ||
  fail "kp 0: exit $rc: $out"
out="$(timeout 20 "$hipctl" gains get --axis 2 --bus "$bus" --timeout 5 2>&1)"
printf '%s\n' "$out" | grep -q '^motor 2: kp 18.4685 ' || fail "kp 0 changed something: $out"

out="$(timeout 20 "$hipctl" gains set --axis 2 --kp 12.5 --kd 0.5 --feedforward off --bus "$bus" --timeout 5 2>&1)"; rc=$?
[ $rc -eq 0 ] || fail "set: exit $rc: $out"
printf '%s\n' "$out" | grep -q '^motor 2: kp 12.5 N m/rad, ki 116.041 N m/(rad s), kd 0.5 N m s/rad' || fail "set read-back: $out"
printf '%s\n' "$out" | grep -q '^feedforward: off$' || fail "set feedforward: $out"

# The gains in force as a [gains] table, into the rig's parameter file, stored, used at next boot.
timeout 20 "$hipctl" gains get --toml --bus "$bus" --timeout 5 > "$tmp/rig.toml" 2>&1 || fail "get --toml: $(cat "$tmp/rig.toml")"
grep -q '^kp = \[18.46' "$tmp/rig.toml" && grep -q '^feedforward = false$' "$tmp/rig.toml" || fail "toml: $(cat "$tmp/rig.toml")"
out="$(timeout 20 "$hipctl" params upload "$tmp/rig.toml" --bus "$bus" --timeout 5 2>&1)"; rc=$?
[ $rc -eq 0 ] || fail "upload: exit $rc: $out"
stop_fw
start_fw
grep -q 'params: record .* in use' "$tmp/fw.log" || fail "boot line"
out="$(timeout 20 "$hipctl" gains get --axis 2 --bus "$bus" --timeout 5 2>&1)"
printf '%s\n' "$out" | grep -q '^motor 2: kp 12.5 N m/rad, ki 116.041 N m/(rad s), kd 0.5 N m s/rad' || fail "after boot: $out"
printf '%s\n' "$out" | grep -q '^feedforward: off$' || fail "after boot feedforward: $out"
stop_fw

sed 's/^kp = \[\([^,]*\), [^,]*,/kp = [\1, 1.0,/' "$tmp/rig.toml" > "$tmp/weak.toml"
out="$("$hipctl" params upload "$tmp/weak.toml" --bus nonsense 2>&1)"; rc=$?
[ $rc -eq 2 ] && printf '%s\n' "$out" | grep -q "^hipctl: error: $tmp/weak.toml: gains.kp\[1\]: below the holding gain 3.68" ||
  fail "weak kp file: exit $rc: $out"
echo "hipctl gains: ok"
