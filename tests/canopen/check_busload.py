# tests/canopen/check_busload.py HIPCTL: `hipctl busload --json` reports the figures of
# firmware/canopen/bus_load.hpp (3 drives, 1 kHz, 1 Mbit/s: cyclic worst case 565 bits, nominal
# 473, with host traffic 700), scales with its
# options, shows the torque probe's load (--torque-probe: 585 bits, with the host frame every
# other period 652.5), and rejects bad values with exit code 2 and one line.
import json
import subprocess
import sys

hipctl = sys.argv[1]


def run(*args):
    return subprocess.run([hipctl, "busload", *args], capture_output=True, text=True)


r = run("--json")
assert r.returncode == 0, r.stderr
d = json.loads(r.stdout)
# By hand: SYNC 55 + 3 x (75 + 95) = 565 bits worst case, 47 + 3 x (63 + 79) = 473 nominal; one
# 8-byte host frame 135 more: 700 bits; 1 us per bit at 1 Mbit/s in a 1000 us period.
assert d["cyclic_worst_case_pct"] == 56.5, d
assert d["cyclic_nominal_pct"] == 47.3, d
assert d["cyclic_worst_case_bits"] == 565 and d["cyclic_nominal_bits"] == 473, d
assert d["cyclic_within_budget"] is True and d["cyclic_budget_pct"] == 60, d
assert d["host_frames"] == 1 and d["with_host_traffic_bits"] == 700, d
assert d["with_host_traffic_pct"] == 70.0 and d["with_host_traffic_within_budget"] is True, d
d = json.loads(run("--json", "--bitrate", "500000").stdout)
assert d["cyclic_worst_case_pct"] == 113.0 and d["cyclic_within_budget"] is False, d
assert d["with_host_traffic_pct"] == 140.0 and d["with_host_traffic_within_budget"] is False, d
d = json.loads(run("--json", "--drives", "1", "--period-us", "2000").stdout)
assert d["cyclic_worst_case_bits"] == 55 + 170 and abs(d["cyclic_worst_case_pct"] - 11.25) < 1e-9, d
assert abs(d["with_host_traffic_pct"] - (55 + 170 + 135) / 20) < 1e-9, d
for bad in (["--drives", "0"], ["--drives", "x"], ["--bitrate", "2000000"], ["--period-us", "-5"]):
    r = run(*bad)
    assert r.returncode == 2, (bad, r.returncode)
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
# The torque probe: one drive's TPDO1 carries 6077 too (6 bytes: 115 bits, 20 more), and the host
# frame comes every other period: 585 + 135 / 2 = 652.5 bits, 65.25 %, within the 70 % budget.
d = json.loads(run("--json", "--torque-probe").stdout)
assert d["cyclic_worst_case_bits"] == 585 and d["cyclic_worst_case_pct"] == 58.5, d
assert d["torque_probe_drives"] == 1 and d["host_frame_periods"] == 2, d
assert d["with_host_traffic_bits"] == 652.5 and d["with_host_traffic_pct"] == 65.25, d
assert d["with_host_traffic_within_budget"] is True, d
text = run("--torque-probe").stdout
assert "torque probe TPDO1 (type 1) x 1" in text and "TPDO1 (type 1) x 2" in text, text
assert "host protocol frames x 1 / 2 periods" in text, text
text = run().stdout
assert "cyclic worst case: 56.5 % (nominal 47.3 %; budget 60 %: ok)" in text, text
assert "with host traffic: 70.0 % (budget 70 %: ok)" in text, text
print("hipctl busload: ok")
