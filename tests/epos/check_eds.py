#!/usr/bin/env python3
"""tests/epos/check_eds.py: checks the emulator's EDS (CiA 306) the way a CANopen tool reads it.

Debian 12 has no python3-canopen package, so the file is parsed with configparser (strict: no
duplicate sections or keys) and checked against CiA 306 rules: object lists, SubNumber, data
types, access types, defaults (including $NODEID), limits. When python-canopen happens to be
importable it also loads the file with canopen.import_od and reads a few objects back.
Usage: check_eds.py FILE
"""
import configparser
import re
import sys

DATA_TYPES = {0x0002: (-128, 127), 0x0003: (-32768, 32767), 0x0004: (-2**31, 2**31 - 1),
              0x0005: (0, 0xFF), 0x0006: (0, 0xFFFF), 0x0007: (0, 0xFFFFFFFF), 0x0009: None}
ACCESS = {"ro", "wo", "rw", "rwr", "rww", "const"}


def fail(msg):
    print(f"check_eds: {msg}")
    sys.exit(1)


def number(text, node_id=1):
    text = text.strip()
    if text.upper().startswith("$NODEID"):
        rest = text[len("$NODEID"):].strip()
        return node_id + (number(rest.lstrip("+")) if rest else 0)
    return int(text, 0)


def check_variable(eds, name):
    sec = eds[name]
    for key in ("ParameterName", "ObjectType", "DataType", "AccessType", "PDOMapping"):
        if key not in sec:
            fail(f"[{name}] has no {key}")
    if int(sec["ObjectType"], 0) != 0x7:
        fail(f"[{name}] ObjectType {sec['ObjectType']} is not VAR")
    dtype = int(sec["DataType"], 0)
    if dtype not in DATA_TYPES:
        fail(f"[{name}] unknown DataType {sec['DataType']}")
    if sec["AccessType"].lower() not in ACCESS:
        fail(f"[{name}] bad AccessType {sec['AccessType']}")
    if sec["PDOMapping"] not in ("0", "1"):
        fail(f"[{name}] bad PDOMapping {sec['PDOMapping']}")
    rng = DATA_TYPES[dtype]
    if rng is None:
        return
    value = number(sec.get("DefaultValue", "0"))
    lo, hi = rng
    if "LowLimit" in sec:
        lo = number(sec["LowLimit"])
    if "HighLimit" in sec:
        hi = number(sec["HighLimit"])
    if not (rng[0] <= lo <= hi <= rng[1]):
        fail(f"[{name}] limits {lo}..{hi} outside the data type")
    if not (rng[0] <= value <= rng[1]):
        fail(f"[{name}] default {value} outside the data type")


def main():
    if len(sys.argv) != 2:
        fail("usage: check_eds.py FILE")
    eds = configparser.ConfigParser(strict=True, interpolation=None)
    eds.optionxform = str
    eds.read(sys.argv[1], encoding="ascii")
    for section in ("FileInfo", "DeviceInfo", "MandatoryObjects", "OptionalObjects", "ManufacturerObjects"):
        if section not in eds:
            fail(f"missing [{section}]")
    if eds["FileInfo"]["EDSVersion"] != "4.0":
        fail("EDSVersion is not 4.0")
    if number(eds["DeviceInfo"]["VendorNumber"]) != 0xFB:
        fail("VendorNumber is not maxon's 0xFB")
    listed = []
    for lst in ("MandatoryObjects", "OptionalObjects", "ManufacturerObjects"):
        n = int(eds[lst]["SupportedObjects"])
        items = [number(eds[lst][str(i)]) for i in range(1, n + 1)]
        if len(eds[lst]) != n + 1:
            fail(f"[{lst}] SupportedObjects={n} but {len(eds[lst]) - 1} entries")
        listed += items
    for must in (0x1000, 0x1001, 0x1018):
        if must not in [number(v) for k, v in eds["MandatoryObjects"].items() if k != "SupportedObjects"]:
            fail(f"mandatory object {must:04X} not listed")
    if len(set(listed)) != len(listed):
        fail("an object is listed twice")
    object_sections = {s for s in eds.sections() if re.fullmatch(r"[0-9A-F]{4}", s)}
    if {int(s, 16) for s in object_sections} != set(listed):
        fail("object sections and object lists disagree")
    subs = 0
    for s in sorted(object_sections):
        kind = int(eds[s]["ObjectType"], 0)
        if kind == 0x7:
            check_variable(eds, s)
            continue
        if kind not in (0x8, 0x9):
            fail(f"[{s}] ObjectType {kind}")
        sub_sections = [x for x in eds.sections() if re.fullmatch(s + r"sub[0-9A-F]+", x)]
        if int(eds[s]["SubNumber"]) != len(sub_sections):
            fail(f"[{s}] SubNumber {eds[s]['SubNumber']} but {len(sub_sections)} sub sections")
        if f"{s}sub0" not in sub_sections:
            fail(f"[{s}] has no sub-index 0")
        highest = number(eds[f"{s}sub0"]["DefaultValue"])
        # Sub 0 is the highest sub-index, except where it counts entries (mappings, 1003).
        counts_entries = s.startswith(("16", "1A")) or s == "1003"
        for x in sub_sections:
            check_variable(eds, x)
            subs += 1
            if not counts_entries and int(x.split("sub")[1], 16) > highest:
                fail(f"[{x}] beyond the highest sub-index {highest}")
    expect = {("1000", None): 0x00020192, ("1018", 1): 0xFB, ("6060", None): 1, ("605A", None): 6,
              ("1800", 1): 0x40000181, ("1801", 1): 0xC0000281, ("1400", 1): 0x201,
              ("6065", None): 2000, ("3001", 2): 15000, ("6502", None): 0x3A5}
    for (idx, sub), want in expect.items():
        name = idx if sub is None else f"{idx}sub{sub:X}"
        got = number(eds[name]["DefaultValue"], node_id=1)
        if got != want:
            fail(f"[{name}] DefaultValue {got:#x}, expected {want:#x}")
    if "1006" in eds:
        fail("1006 must be absent (the EPOS4 uses 60C2)")
    # 6502 (CiA 402: mode m in 1..10 is bit m - 1) must advertise the power-up mode 6060/6061 and
    # the objects the advertised modes need must be there.
    modes = number(eds["6502"]["DefaultValue"])
    for idx in ("6060", "6061"):
        m = number(eds[idx]["DefaultValue"])
        if not (1 <= m <= 10 and modes >> (m - 1) & 1):
            fail(f"[{idx}] default mode {m} is not advertised in 6502 ({modes:#x})")
    needs = {0: ("607A", "6081", "6083", "6084", "6086"), 2: ("60FF", "6083", "6084"), 5: ("6098", "6099", "609A", "607C", "30B1", "30B2"),
             7: ("607A", "60C2"), 8: ("60FF",), 9: ("6071",)}
    for b, objects in needs.items():
        for o in objects:
            if modes >> b & 1 and o not in eds:
                fail(f"6502 bit {b} advertised but [{o}] is missing")
    tool = "configparser"
    try:
        import canopen  # noqa: F401  (not packaged in Debian 12; used when present)
        od = canopen.import_od(sys.argv[1], node_id=1)
        if od[0x1800][1].default != 0x40000181 or od[0x6040].data_type != 0x0006:
            fail("python-canopen read different values")
        tool = "python-canopen"
    except ImportError:
        pass
    print(f"check_eds: {len(listed)} objects, {subs} sub-indices, parsed with {tool}: OK")


if __name__ == "__main__":
    main()
