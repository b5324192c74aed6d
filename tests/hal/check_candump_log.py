# tests/hal/check_candump_log.py LOG [MIN_FRAMES]: a candump log (candump -L format, as the lockstep
# runner and `hipctl record` write it) reads back exactly in the tools people use on it. The lines
# are parsed here strictly (can-utils lib.c syntax), then compared frame by frame, id, flags, data
# and timestamp, with python-can's CanutilsLogReader on the log and, after can-utils' log2asc,
# with python-can's ASCReader and this script's own reading of the ASC file (times relative to the
# first frame, as log2asc writes them). The stamps must not decrease and the seconds field must
# never be 0 (log2asc takes a zero seconds field for "no start time yet" and stamps such frames
# with the first one's time).
import re
import subprocess
import sys
import tempfile

import can

LINE = re.compile(r"^\((\d+)\.(\d{6})\) (\S+) ([0-9A-F]{3}|[0-9A-F]{8})#(R[0-8]?|(?:[0-9A-F]{2}){0,8})$")
ASC = re.compile(r"^\s*(\d+)\.(\d{6}) (\d+)\s+([0-9A-F]+)(x?)\s+Rx\s+([dr]) (\d)((?: [0-9A-F]{2})*)\s*$")


def fail(why):
    print("check_candump_log: " + why)
    sys.exit(1)


def read_log(path):
    frames = []
    for n, text in enumerate(open(path).read().splitlines(), 1):
        m = LINE.match(text)
        if not m:
            fail(f"{path}:{n}: not a candump log line: {text!r}")
        sec, usec, channel, ident, body = m.groups()
        rtr = body.startswith("R")
        data = b"" if rtr else bytes.fromhex(body)
        dlc = (int(body[1:]) if len(body) > 1 else 0) if rtr else len(data)
        frames.append({"us": int(sec) * 1_000_000 + int(usec), "sec": int(sec), "channel": channel,
                       "id": int(ident, 16), "ext": len(ident) == 8, "rtr": rtr, "dlc": dlc, "data": data})
    return frames


def main():
    path = sys.argv[1]
    min_frames = int(sys.argv[2]) if len(sys.argv) > 2 else 1
    frames = read_log(path)
    if len(frames) < min_frames:
        fail(f"{path}: {len(frames)} frames, expected at least {min_frames}")
    for i, f in enumerate(frames):
        if f["sec"] == 0:
            fail(f"{path}:{i + 1}: the seconds field is 0")
        if i and f["us"] < frames[i - 1]["us"]:
            fail(f"{path}:{i + 1}: the stamp goes back {frames[i - 1]['us'] - f['us']} us")

    msgs = list(can.io.CanutilsLogReader(path))
    if len(msgs) != len(frames):
        fail(f"python-can read {len(msgs)} frames of {len(frames)}")
    for i, (f, m) in enumerate(zip(frames, msgs)):
        got = (round(m.timestamp * 1e6), m.arbitration_id, m.is_extended_id, m.is_remote_frame, m.dlc,
               bytes(m.data) if not m.is_remote_frame else b"")
        want = (f["us"], f["id"], f["ext"], f["rtr"], f["dlc"], f["data"])
        if got != want:
            fail(f"python-can, line {i + 1}: {got} instead of {want}")

    channels = sorted({f["channel"] for f in frames})
    with tempfile.TemporaryDirectory() as tmp:
        asc = tmp + "/log.asc"
        r = subprocess.run(["log2asc", "-I", path, "-O", asc, *channels], capture_output=True, text=True)
        if r.returncode != 0:
            fail(f"log2asc: exit {r.returncode}: {r.stderr.strip()}")
        rows = []
        for text in open(asc).read().splitlines():
            m = ASC.match(text)
            if m:
                rows.append(m.groups())
            elif re.match(r"^\s*\d+\.\d+ ", text):
                fail(f"log2asc wrote a frame line this check does not read: {text!r}")
        if len(rows) != len(frames):
            fail(f"log2asc wrote {len(rows)} frames of {len(frames)}")
        t0 = frames[0]["us"]
        for i, (f, row) in enumerate(zip(frames, rows)):
            sec, usec, chan, ident, x, kind, dlc, data = row
            got = (int(sec) * 1_000_000 + int(usec), int(chan), int(ident, 16), x == "x", kind == "r", int(dlc),
                   bytes.fromhex(data.replace(" ", "")))
            want = (f["us"] - t0, channels.index(f["channel"]) + 1, f["id"], f["ext"], f["rtr"], f["dlc"], f["data"])
            if got != want:
                fail(f"log2asc, frame {i + 1}: {got} instead of {want}")
        back = list(can.io.ASCReader(asc))
        if len(back) != len(frames):
            fail(f"python-can read {len(back)} frames of {len(frames)} from log2asc's output")
        for i, (f, m) in enumerate(zip(frames, back)):
            got = (round(m.timestamp * 1e6), m.arbitration_id, m.is_extended_id, m.is_remote_frame,
                   bytes(m.data) if not m.is_remote_frame else b"")
            want = (f["us"] - t0, f["id"], f["ext"], f["rtr"], f["data"])
            if got != want:
                fail(f"python-can on log2asc's output, frame {i + 1}: {got} instead of {want}")
    print(f"check_candump_log: {path}: {len(frames)} frames read back exactly "
          f"(python-can, log2asc + python-can), stamps non-decreasing")


main()
