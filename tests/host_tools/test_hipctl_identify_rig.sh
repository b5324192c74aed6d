#!/usr/bin/env bash
# tests/host_tools/test_hipctl_identify_rig.sh HIPCTL HIP_FIRMWARE HIP_SIM PYTHON PERIOD HARMONICS
# MAX_ERROR_PCT CONDITION: `hipctl identify --bus` (no recording) against hip-firmware and hip-sim (drives
# and plant in real time) over the software bus, inside tests/hal/run_in_netns.sh: the periodic
# excitation runs three times, each with one drive's actual torque (6077, remapped into its TPDO1)
# captured at 1 kHz; the fit writes identified.toml, the report and the torque CSV, and the
# recording it fitted fits again with --recording to the same figure. The fit's residual on the
# excitation (percent RMS of peak) must be within MAX_ERROR_PCT (the measured value plus its
# run-to-run spread), the excitation's planned condition number is CONDITION (the design is
# deterministic for its period, harmonics and seed); the drives end disabled with the probe off. Bad input: one line, exit 2.
set -u
hipctl="$1"; fw="$2"; sim="$3"; py="$4"; period="$5"; harmonics="$6"; max_pct="$7"; cond="$8"
bus="udp:239.74.163.2:43185"
. "$(dirname "$0")/bench_up.sh"  # tmp, pids, cleanup at exit; fail() with both logs; chrt when root
# Three runs and their fetches keep the bench up for half a minute or more: the watches a stall of
# the machine would trip are bench_up.sh's lengthened ones.
bench_start
bench_stable_ready

mkdir -p "$tmp/id"
t0=$(date +%s.%N)
out="$(timeout 400 "$hipctl" identify --bus "$bus" --out "$tmp/id" --period "$period" --harmonics "$harmonics" --timeout 2 2>&1)"; rc=$?
t1=$(date +%s.%N)
echo "$out"
[ $rc -eq 0 ] || fail "identify: exit $rc: $(printf '%s\n' "$out" | tail -3)"
printf '%s\n' "$out" | grep -q "^identify: excitation [0-9.]* s, $harmonics harmonics, condition number $cond\$" ||
  fail "the excitation's condition number is not $cond: $(printf '%s\n' "$out" | grep '^identify: excitation')"
[ "$(bench_faults)" -eq 0 ] || fail "a fault latched: $(grep '^hip-firmware: fault ' "$tmp/fw.out" | tail -1)"
for f in identified.toml identify_report.txt identify_torques.csv identify_recording.csv identify_excitation.csv; do
  [ -s "$tmp/id/$f" ] || fail "identify wrote no $f"
done
"$hipctl" status --bus "$bus" 2>&1 | grep -q '^mode *ready' || fail "the drives are not disabled after identify"

mkdir -p "$tmp/again"
again="$("$hipctl" identify --recording "$tmp/id/identify_recording.csv" --out "$tmp/again" 2>&1)" ||
  fail "identify --recording on the rig's recording: $again"

"$py" - "$tmp/id" "$tmp/again" "$max_pct" "$period" "$t0" "$t1" <<'PY' || fail "identify output check"
import csv, re, sys
d, again, max_pct, period, took = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4]), float(sys.argv[6]) - float(sys.argv[5])
rows = list(csv.DictReader(open(d + "/identify_recording.csv")))
assert len(rows) >= 1000 * period, len(rows)
peak = [max(abs(float(r["taum%d" % k])) for r in rows) for k in (1, 2, 3)]
assert min(peak) > 0.01, peak  # every motor's actual torque is there, not zeros
def pct(path):
    m = re.search(r"on the recorded run: ([0-9.]+) % RMS of peak", open(path).read())
    assert m, open(path).read()[-800:]
    return float(m.group(1))
p, q = pct(d + "/identify_report.txt"), pct(again + "/identify_report.txt")
m = re.search(r"regressor condition \(columns normalised\) ([0-9.]+)", open(d + "/identify_report.txt").read())
print("identify on the rig: %d samples, peak actual torque %.3f %.3f %.3f N m, residual %.2f %% of peak (refit %.2f %%), fitted regressor condition %s, %.1f s in all"
      % (len(rows), peak[0], peak[1], peak[2], p, q, m.group(1) if m else "?", took))
assert abs(p - q) < 1e-9, (p, q)
assert p <= max_pct, (p, max_pct)
PY

out="$("$hipctl" identify --bus "$bus" --out "$tmp/id" --period 9 2>&1)"; rc=$?
[ $rc -eq 2 ] && [ "$(printf '%s\n' "$out" | wc -l)" -eq 1 ] || fail "--period 9: exit $rc: $out"
out="$("$hipctl" identify --bus "$bus" --recording x.csv --out "$tmp/id" 2>&1)"; rc=$?
[ $rc -eq 2 ] || fail "--bus with --recording: exit $rc: $out"
echo "hipctl identify on the rig: ok"
