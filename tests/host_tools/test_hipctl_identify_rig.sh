#!/usr/bin/env bash
# tests/host_tools/test_hipctl_identify_rig.sh HIPCTL HIP_FIRMWARE HIP_SIM PYTHON TORQUE PERIOD
# PERIODS HARMONICS MAX_ERROR_PCT CONDITION [MAX_VALIDATION_PCT]: `hipctl identify --bus --torque TORQUE` (no
# recording) against hip-firmware and hip-sim (drives and plant in real time) over the software
# bus, inside tests/hal/run_in_netns.sh.
#   commanded: one run of PERIODS periods, the commanded torques captured at 1 kHz, then the
#     validation run (a random series of another period) the fit is judged on too, its residual
#     within MAX_VALIDATION_PCT; the joint is enabled throughout and left enabled (the plant has
#     no holding brake, like the paper's rig: a disable would drop it).
#   actual: three runs, each with one drive's actual torque (6077, remapped into its TPDO1), the
#     drives disabled between them: hip-sim, hip-firmware and the fit are given a parameter file
#     with holding brakes ([brake] fitted = true), and the drives end disabled with the probe off.
# The fit writes identified.toml, the report and the torque CSV, and the recording it fitted fits
# again with --recording to the same figure. The fit's residual on the excitation (percent RMS of
# peak) must be within MAX_ERROR_PCT (the measured value plus its run-to-run spread); the
# excitation's planned condition number is CONDITION (the design is deterministic for its period,
# harmonics and seed). Bad input (each one line, exit 2, nothing sent): a period over the range,
# --bus with --recording, --torque actual without brakes, a run too short for the fit.
set -u
hipctl="$1"; fw="$2"; sim="$3"; py="$4"; torque="$5"; period="$6"; periods="$7"; harmonics="$8"
max_pct="$9"; cond="${10}"; max_val_pct="${11:-}"
bus="udp:239.74.163.2:43185"
. "$(dirname "$0")/bench_up.sh"  # tmp, pids, cleanup at exit; fail() with both logs; chrt when root

# Bad input first: refused before the bus is opened, so no bench is needed.
one_line_exit2() {
  local what=$1; shift
  local out rc
  out="$("$hipctl" identify "$@" 2>&1)"; rc=$?
  [ $rc -eq 2 ] && [ "$(printf '%s\n' "$out" | wc -l)" -eq 1 ] || fail "$what: exit $rc: $out"
  printf '%s\n' "$out"
}
mkdir -p "$tmp/bad"
one_line_exit2 "--period 9" --bus "$bus" --out "$tmp/bad" --period 9 > /dev/null
out="$("$hipctl" identify --bus "$bus" --recording x.csv --out "$tmp/bad" 2>&1)"; rc=$?
[ $rc -eq 2 ] || fail "--bus with --recording: exit $rc: $out"
one_line_exit2 "--torque actual without brakes" --bus "$bus" --out "$tmp/bad" --torque actual |
  grep -q "no holding brake" || fail "--torque actual without brakes: not named"
one_line_exit2 "a run too short" --bus "$bus" --out "$tmp/bad" --period 2 --periods 1 |
  grep -q "too few for .* base parameters" || fail "--period 2 --periods 1: not named"

opts=(--torque "$torque")
refit_opts=()  # the nominal parameters the refit starts from, as the rig's fit did
if [ "$torque" = actual ]; then
  sed 's/^fitted = false$/fitted = true/' "$(dirname "$0")/../../config/default.toml" > "$tmp/brakes.toml"
  grep -q '^fitted = true$' "$tmp/brakes.toml" || fail "config/default.toml has no '[brake] fitted = false' line"
  sim_opts+=(--params "$tmp/brakes.toml")
  fw_opts+=(--config "$tmp/brakes.toml")
  opts+=(--params "$tmp/brakes.toml")
  refit_opts+=(--params "$tmp/brakes.toml")
  end_mode=ready
else
  end_mode=enabled
fi

# The runs and their fetches keep the bench up for half a minute or more: the watches a stall of
# the machine would trip are bench_up.sh's lengthened ones, and a failure during a proven stall
# (bench_attempts) is repeated on a fresh bench.
attempt() {
  bench_start
  bench_stable_ready
  rm -rf "$tmp/id"; mkdir -p "$tmp/id"
  local t0 t1 out rc
  t0=$(date +%s.%N)
  out="$(timeout 400 "$hipctl" identify --bus "$bus" --out "$tmp/id" --period "$period" \
         --periods "$periods" --harmonics "$harmonics" --timeout 2 "${opts[@]}" 2>&1)"; rc=$?
  t1=$(date +%s.%N)
  printf '%s\n' "$out" | grep -v '^  t \|^ *[0-9]\+  '
  [ $rc -eq 0 ] || fail "identify: exit $rc: $(printf '%s\n' "$out" | tail -3)"
  printf '%s\n' "$out" | grep -q "^identify: excitation [0-9.]* s, $harmonics harmonics, condition number $cond\$" ||
    fail "the excitation's condition number is not $cond: $(printf '%s\n' "$out" | grep '^identify: excitation')"
  [ "$(bench_faults)" -eq 0 ] || fail "a fault latched: $(grep '^hip-firmware: fault ' "$tmp/fw.out" | tail -1)"
  for f in identified.toml identify_report.txt identify_torques.csv identify_recording.csv identify_excitation.csv; do
    [ -s "$tmp/id/$f" ] || fail "identify wrote no $f"
  done
  "$hipctl" status --bus "$bus" 2>&1 | grep -q "^mode *$end_mode" ||
    fail "the controller is not $end_mode after identify: $("$hipctl" status --bus "$bus" 2>&1 | head -1)"
  echo "$t0 $t1" > "$tmp/took"
}
bench_attempts "identify --torque $torque" attempt

mkdir -p "$tmp/again"
again="$("$hipctl" identify --recording "$tmp/id/identify_recording.csv" --out "$tmp/again" "${refit_opts[@]}" 2>&1)" ||
  fail "identify --recording on the rig's recording: $again"

read -r t0 t1 < "$tmp/took"
"$py" - "$tmp/id" "$tmp/again" "$max_pct" "$period" "$periods" "$t0" "$t1" "$torque" "$max_val_pct" <<'PY' || fail "identify output check"
import csv, re, sys
d, again = sys.argv[1], sys.argv[2]
max_pct, period, periods = float(sys.argv[3]), float(sys.argv[4]), int(sys.argv[5])
took, torque, max_val = float(sys.argv[7]) - float(sys.argv[6]), sys.argv[8], sys.argv[9]
rows = list(csv.DictReader(open(d + "/identify_recording.csv")))
# commanded: exactly the excitation's cycles; actual: the stretch where the three runs agree
need = round(1000 * period * periods) * (1 if torque == "commanded" else 0.9)
assert len(rows) >= need, (len(rows), need)
peak = [max(abs(float(r["taum%d" % k])) for r in rows) for k in (1, 2, 3)]
assert min(peak) > 0.01, peak  # every motor's torque is there, not zeros
def pct(path, run="recorded"):
    m = re.search(r"on the %s run: ([0-9.]+) %% RMS of peak" % run, open(path).read())
    assert m, (run, open(path).read()[-800:])
    return float(m.group(1))
p, q = pct(d + "/identify_report.txt"), pct(again + "/identify_report.txt")
v = pct(d + "/identify_report.txt", "validation") if max_val else None
if max_val:
    assert len(list(csv.DictReader(open(d + "/identify_validation_recording.csv")))) >= 3000
m = re.search(r"regressor condition \(columns normalised\) ([0-9.]+)", open(d + "/identify_report.txt").read())
print("identify on the rig (%s torques): %d samples, peak torque %.3f %.3f %.3f N m, residual %.2f %% of peak "
      "(refit %.2f %%), on the validation run %s, fitted regressor condition %s, %.1f s in all"
      % (torque, len(rows), peak[0], peak[1], peak[2], p, q, "%.2f %%" % v if v is not None else "-",
         m.group(1) if m else "?", took))
assert abs(p - q) < 1e-9, (p, q)
assert p <= max_pct, (p, max_pct)
if max_val:
    assert v <= float(max_val), (v, max_val)
PY
echo "hipctl identify --torque $torque on the rig: ok"
