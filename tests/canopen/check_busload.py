# tests/canopen/check_busload.py HIPCTL: `hipctl busload --json` reports the figures of
# firmware/canopen/bus_load.hpp (3 drives, 1 kHz, 1 Mbit/s: 565 / 473 bits), scales with its
# options, and rejects bad values with exit code 2 and one line.
import json
import subprocess
import sys

hipctl = sys.argv[1]


def run(*args):
    return subprocess.run([hipctl, "busload", *args], capture_output=True, text=True)


r = run("--json")
assert r.returncode == 0, r.stderr
d = json.loads(r.stdout)
assert d["worst_case_load_pct"] == 56.5, d
assert d["nominal_load_pct"] == 47.3, d
assert d["worst_case_bits"] == 565 and d["nominal_bits"] == 473, d
assert d["within_budget"] is True, d
d = json.loads(run("--json", "--bitrate", "500000").stdout)
assert d["worst_case_load_pct"] == 113.0 and d["within_budget"] is False, d
d = json.loads(run("--json", "--drives", "1", "--period-us", "2000").stdout)
assert d["worst_case_bits"] == 55 + 170 and abs(d["worst_case_load_pct"] - 11.25) < 1e-9, d
for bad in (["--drives", "0"], ["--drives", "x"], ["--bitrate", "2000000"], ["--period-us", "-5"]):
    r = run(*bad)
    assert r.returncode == 2, (bad, r.returncode)
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
text = run().stdout
assert "56.5 % worst case" in text and "47.3 % nominal" in text, text
print("hipctl busload: ok")
