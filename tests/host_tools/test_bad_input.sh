#!/usr/bin/env bash
# tests/host_tools/test_bad_input.sh HIPCTL HIP_SIM HIP_FIRMWARE EPOS_SIM: bad input to the command-line
# tools, table-driven. Each row is one call that must end at once with its exit status (2 for bad
# input, 1 for a run that failed) and one line on stderr naming the problem; a call that hangs (a device read as a file, a NaN time that never
# passes) is killed after 20 s and fails the test. No call reaches a bus: every value is refused
# before anything is opened.
set -u
hipctl="$1"; sim="$2"; fw="$3"; epos="$4"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
mkfifo "$tmp/a_fifo"
mkdir "$tmp/fifo_dir" && mkfifo "$tmp/fifo_dir/telemetry.csv"
truncate -s 17M "$tmp/huge.toml"   # sparse: over the 16 MiB input limit (hal/linux/text_file.hpp)
truncate -s 17M "$tmp/huge.csv"
printf '[motor]\nresistence = 0.3\n' > "$tmp/unknown_key.toml"
printf '[geometry]\ndensity = 7800\n' > "$tmp/geometry_density.toml"
printf '[geometry]\nl3 = 0.2\n' > "$tmp/geometry_length.toml"
printf '[motor]\nresistance = 0.3 # a comment with a \001 in it\n' > "$tmp/control_in_comment.toml"
printf '"a\037b" = 1\n' > "$tmp/control_in_key.toml"
printf '[motor]\nresistance = 0.3\177\n' > "$tmp/del_byte.toml"
printf '0 0 0 0\n1e300 0.1 0 0\n' > "$tmp/time_1e300.csv"
printf '[geo\000metry]\ndensity = 2700\n' > "$tmp/nul_in_header.toml"
printf '[geo\357\273\277metry]\ndensity = 2700\n' > "$tmp/bom_in_header.toml"
mkdir "$tmp/a_directory"
failures=0; cases=0

# expect EXIT STDERR-SUBSTRING -- COMMAND...
expect() {
  local want="$1" needle="$2"; shift 3
  cases=$((cases + 1))
  local err rc
  err="$(cd "$tmp" && timeout 20 "$@" 2>&1 >/dev/null)"; rc=$?
  if [ $rc -eq 124 ]; then
    echo "FAIL (hang, killed after 20 s): $*"; failures=$((failures + 1)); return
  fi
  if [ $rc -ne "$want" ]; then
    echo "FAIL (exit $rc, want $want): $* -> $err"; failures=$((failures + 1)); return
  fi
  if [ "$(printf '%s\n' "$err" | wc -l)" -ne 1 ] || ! printf '%s' "$err" | grep -qF -- "$needle"; then
    echo "FAIL (stderr is not one line naming '$needle'): $* -> $err"; failures=$((failures + 1)); return
  fi
}

# Files that are not files: a device never ends, a directory reads as empty (silent defaults).
expect 2 "/dev/zero: is a character device, not a parameter file" -- "$hipctl" torque --params /dev/zero --csv t.csv
expect 2 "/dev/zero: is a character device, not a parameter file" -- "$hipctl" size --params /dev/zero
expect 2 "/dev/zero: is a character device, not a trajectory file" -- "$hipctl" size --trajectory /dev/zero
expect 2 "/dev/zero: is a character device, not a trajectory file" -- "$hipctl" run /dev/zero
expect 2 "/dev/zero: is a character device, not a drive configuration file" -- "$hipctl" config restore 1 /dev/zero
expect 2 "--method: '33' is not a homing method here; one of stop-positive-index (-1)" -- "$hipctl" home --bus udp --method 33
expect 2 "--method: 'spiral' is not a homing method here" -- "$hipctl" home --bus udp --method spiral
expect 2 "/dev/zero: is a character device, not a parameter file" -- "$fw" --bus udp --config /dev/zero
expect 2 "a_directory: is a directory, not a parameter file" -- "$hipctl" torque --params a_directory --csv t.csv
expect 2 "a_directory: is a directory, not a parameter file" -- "$sim" --lockstep --params a_directory
expect 2 "a_directory: is a directory, not a parameter file" -- "$fw" --bus udp --config a_directory
expect 2 "a_fifo: is a pipe, not a parameter file" -- "$hipctl" torque --params a_fifo --csv t.csv
expect 2 "a_fifo: is a pipe, not a parameter file" -- "$fw" --bus udp --config a_fifo
expect 2 "a_fifo: is a pipe, not a trajectory file" -- "$hipctl" size --trajectory a_fifo
expect 2 "a_fifo: is a pipe, not a drive configuration file" -- "$hipctl" config restore 1 a_fifo
expect 2 "huge.toml: parameter file of 17825792 bytes is larger than the 16777216 bytes accepted" -- "$hipctl" size --params huge.toml
expect 2 "huge.toml: parameter file of 17825792 bytes is larger than the 16777216 bytes accepted" -- "$sim" --lockstep --params huge.toml
expect 2 "huge.csv: trajectory file of 17825792 bytes is larger than the 16777216 bytes accepted" -- "$hipctl" run huge.csv
expect 2 "a table spans at most 4294.967295 s" -- "$hipctl" size --trajectory time_1e300.csv
# Bytes that toml++ asserts on inside a key.
expect 2 "byte 5 is NUL" -- "$hipctl" torque --params nul_in_header.toml --csv t.csv
expect 2 "starts a byte-order mark inside the text" -- "$hipctl" torque --params bom_in_header.toml --csv t.csv
# Keys that would be taken and change nothing: a misspelt key, the fixed [geometry] (the bodies
# carry the mass properties; params_toml.cpp says why).
expect 2 "unknown_key.toml: motor.resistence: unknown key" -- "$hipctl" size --params unknown_key.toml
expect 2 "geometry.density: 7800.0 differs from the mechanism's 2700.0: [geometry] is fixed" -- "$hipctl" size --params geometry_density.toml
expect 2 "geometry.l3: 0.2 differs from the mechanism's 0.18: [geometry] is fixed" -- "$fw" --bus udp --config geometry_length.toml
expect 2 "geometry.density: 7800.0 differs" -- "$sim" --lockstep --params geometry_density.toml
# Control bytes TOML 1.0 allows nowhere (not in comments, strings or keys), refused before toml++.
expect 2 "is the control character 0x01 (not TOML text" -- "$hipctl" size --params control_in_comment.toml
expect 2 "is the control character 0x1F (not TOML text" -- "$hipctl" torque --params control_in_key.toml --csv t.csv
expect 2 "is the control character 0x7F (not TOML text" -- "$fw" --bus udp --config del_byte.toml
# Times and values that are not finite numbers, or out of range.
expect 2 "--timeout: 'nan' is not a finite number" -- "$hipctl" can dump udp --timeout nan
expect 2 "--for: 'nan' is not a finite number" -- "$hipctl" record --bus udp --out rec --for nan
expect 2 "--duration: 'nan' is not a finite number" -- "$sim" --lockstep --duration nan
expect 2 "--duration: 'inf' is not a finite number" -- "$fw" --bus udp --duration inf
expect 2 "--timeout: -1 is outside" -- "$hipctl" can dump udp --timeout -1
expect 2 "--timeout: 'inf' is not a finite number" -- "$hipctl" can dump udp --timeout inf
expect 2 "--for: -1 is outside" -- "$hipctl" record --bus udp --out rec --for -1
expect 2 "--for: 'inf' is not a finite number" -- "$hipctl" record --bus udp --out rec --for inf
expect 2 "--duration: -1 is outside" -- "$sim" --bus udp --duration -1
expect 2 "--duration: 'inf' is not a finite number" -- "$sim" --bus udp --duration inf
expect 2 "--duration: 'nan' is not a finite number" -- "$fw" --bus udp --duration nan
expect 2 "--payload-mass: 'nan' is not a finite number" -- "$hipctl" size --payload-mass nan
expect 2 "--payload-com: 1e300,0,0 is more than" -- "$hipctl" size --payload-com 1e300,0,0
expect 2 "--threshold: 'nan' is not a finite number" -- "$hipctl" workspace --threshold nan
expect 2 "--bandwidth: 1e9 is outside" -- "$sim" --lockstep --bandwidth 1e9
# A run that faulted is not a result: a bandwidth inside the range that the torque limit cannot
# follow ends the lockstep run with exit 1 (a failed run, not bad input) and names the fault.
expect 1 "the closed loop faulted 1 times (first: torque_limit); the figures above are not a run" -- "$sim" --lockstep --bandwidth 200
expect 2 "--dt: 'nan' is not a finite number" -- "$hipctl" torque --csv t.csv --dt nan
expect 2 "--timeout: 'nan' is not a finite number" -- "$hipctl" sdo read 1 0x6041 --timeout nan
expect 2 "--timeout: -1 is outside" -- "$hipctl" move --bus udp --to 1,0,0 --timeout -1
expect 2 "--timeout: 'nan' is not a finite number" -- "$hipctl" status --bus udp --timeout nan
expect 2 "--for: 'nan' is not a finite number" -- "$hipctl" jog --bus udp --axis alpha --velocity 0.1 --for nan
# Output paths are checked before the work: nothing is computed, nothing is left behind.
expect 2 "--csv: a_directory: is a directory, not a CSV file" -- "$hipctl" torque --csv a_directory
expect 2 "folder '/nonexistent' does not exist" -- "$hipctl" torque --csv t.csv --png /nonexistent/x.png
expect 2 "--telemetry: /nonexistent/fw.csv: cannot write the telemetry CSV: folder '/nonexistent' does not exist" -- "$fw" --bus udp --telemetry /nonexistent/fw.csv
expect 2 "--pose-log: /nonexistent/pose.csv: cannot write the pose log: folder '/nonexistent' does not exist" -- "$sim" --bus udp --pose-log /nonexistent/pose.csv
expect 2 "--pose-log: a_directory: is a directory, not a pose log" -- "$sim" --bus udp --pose-log a_directory
expect 2 "--out: huge.csv: cannot create the --out folder" -- "$sim" --lockstep --out huge.csv
# epos-sim: a bus that names no bus and an EDS path that cannot be written are bad input.
expect 2 "epos-sim: --bus: " -- "$epos" --bus nosuchbus:x
expect 2 "epos-sim: --write-eds: /nonexistent/x.eds: cannot write the CiA 306 EDS file: folder '/nonexistent' does not exist" -- "$epos" --write-eds /nonexistent/x.eds
expect 2 "epos-sim: --write-eds: a_directory: is a directory, not a CiA 306 EDS file" -- "$epos" --write-eds a_directory
expect 2 "--png: /nonexistent/w.png: cannot write the PNG file: folder '/nonexistent' does not exist" -- "$hipctl" workspace --png /nonexistent/w.png
expect 2 "/dev/zero: is a character device, not a recording" -- "$hipctl" identify --recording /dev/zero --out .
expect 2 "fifo_dir/telemetry.csv: not a regular file" -- "$hipctl" plot fifo_dir --png
leftovers="$(find "$tmp" -name '*.tmp' -o -name 't.csv' -o -name rec | head -3)"
[ -z "$leftovers" ] || { echo "FAIL: refused calls left files behind: $leftovers"; failures=$((failures + 1)); }

echo "bad input: $cases cases, $failures failed"
[ $failures -eq 0 ]
