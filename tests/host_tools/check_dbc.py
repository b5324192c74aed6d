# tests/host_tools/check_dbc.py DBC SOURCE_DIR: the committed DBC (host_tools/dbc/hipjoint.dbc) is
# read with a strict parser (every line one of the statements `hipctl dbc` writes, in DBC syntax;
# Debian 12 has no cantools) and checked the way a cantools-class tool uses it: every signal fits
# its message and overlaps no other; every stated minimum and maximum is encodable with the
# signal's factor, offset, length and sign (a limit rounded past the raw range, 4294.97 for a field
# that ends at 4294.967295, makes such tools refuse values inside the stated range); the value
# tables (VAL_) name values the signal can carry; and the tables of the mode, fault code, command
# and reply result equal the firmware's names, read here from the firmware's sources
# (mode_machine.hpp, fault_codes.hpp, host_protocol.hpp), not from the generator.
import re
import sys

NUM = r"-?\d+(?:\.\d+)?(?:e[+-]\d+)?"
STATEMENTS = {
    "version": re.compile(r'^VERSION "[^"]*"$'),
    "ns": re.compile(r"^NS_ :$"),
    "ns_entry": re.compile(r"^\t(CM_|VAL_|SIG_VALTYPE_)$"),
    "bs": re.compile(r"^BS_:$"),
    "bu": re.compile(r"^BU_:( \w+)+$"),
    "bo": re.compile(r"^BO_ (\d+) (\w+): (\d) (\w+)$"),
    "sg": re.compile(rf'^ SG_ (\w+) : (\d+)\|(\d+)@([01])([+-]) \(({NUM}),({NUM})\) \[({NUM})\|({NUM})\] "([^"]*)" (\w+)$'),
    "cm": re.compile(r'^CM_ BO_ (\d+) "([^"]*)";$'),
    "valtype": re.compile(r"^SIG_VALTYPE_ (\d+) (\w+) : ([12]);$"),
    "val": re.compile(r'^VAL_ (\d+) (\w+)((?: \d+ "\w+")+) ;$'),
    "blank": re.compile(r"^$"),
}


def fail(why):
    print("check_dbc: " + why)
    sys.exit(1)


def parse(path):
    messages, values, float_signals = {}, {}, set()
    current = None
    for n, line in enumerate(open(path).read().split("\n"), 1):
        for kind, rx in STATEMENTS.items():
            m = rx.match(line)
            if m:
                break
        else:
            fail(f"{path}:{n}: not a DBC statement this file should hold: {line!r}")
        if kind == "bo":
            current = int(m[1])
            if current in messages:
                fail(f"{path}:{n}: message {current} defined twice")
            messages[current] = {"name": m[2], "length": int(m[3]), "signals": {}}
        elif kind == "sg":
            if current is None:
                fail(f"{path}:{n}: a signal outside a message")
            messages[current]["signals"][m[1]] = {
                "start": int(m[2]), "length": int(m[3]), "little_endian": m[4] == "1", "signed": m[5] == "-",
                "factor": float(m[6]), "offset": float(m[7]), "min": float(m[8]), "max": float(m[9]),
                "text": (m[6], m[8], m[9]), "line": n}
        elif kind == "valtype":
            float_signals.add((int(m[1]), m[2]))
        elif kind == "val":
            pairs = re.findall(r' (\d+) "(\w+)"', m[3])
            values[(int(m[1]), m[2])] = {int(v): name for v, name in pairs}
        elif kind == "blank":
            current = None
    return messages, values, float_signals


def check_signals(messages, float_signals):
    for mid, msg in messages.items():
        used = set()
        for name, s in msg["signals"].items():
            where = f"{msg['name']}.{name}"
            if not s["little_endian"]:
                fail(f"{where}: expected Intel byte order (@1)")
            bits = range(s["start"], s["start"] + s["length"])
            if bits.stop > 8 * msg["length"]:
                fail(f"{where}: bits {bits.start}..{bits.stop - 1} outside the {msg['length']}-byte message")
            if used & set(bits):
                fail(f"{where}: overlaps another signal")
            used |= set(bits)
            if s["factor"] == 0:
                fail(f"{where}: factor 0")
            if s["min"] > s["max"]:
                fail(f"{where}: minimum {s['min']} above maximum {s['max']}")
            if (mid, name) in float_signals:
                if s["length"] != 32:
                    fail(f"{where}: an IEEE float signal must be 32 bits")
                if max(abs(s["min"]), abs(s["max"])) > 3.4028234663852886e38:
                    fail(f"{where}: range beyond float32")
                continue
            lo, hi = (-(1 << (s["length"] - 1)), (1 << (s["length"] - 1)) - 1) if s["signed"] else (0, (1 << s["length"]) - 1)
            for which in ("min", "max"):
                raw = round((s[which] - s["offset"]) / s["factor"])
                if not lo <= raw <= hi:
                    fail(f"{where}: stated {which} {s['text'][1 if which == 'min' else 2]} needs raw {raw}, "
                         f"outside the field's {lo}..{hi} (factor {s['text'][0]})")


def source_names(source_dir):
    mode_src = open(source_dir + "/firmware/control/mode_machine.hpp").read()
    fault_src = open(source_dir + "/firmware/control/fault_codes.hpp").read()
    proto_src = open(source_dir + "/firmware/app/host_protocol.hpp").read()

    def enum_values(src, enum):
        body = re.search(r"enum class " + enum + r" : std::uint8_t \{(.*?)\};", src, re.S)[1]
        return {k: int(v) for k, v in re.findall(r"(k\w+) = (\d+)", body)}

    def switch_names(src, enum):
        return dict(re.findall(r"case " + enum + r"::(k\w+):\s*return \"([^\"]+)\";", src))

    def table(enum, src_values, src_names):
        vals = enum_values(src_values, enum)
        names = switch_names(src_names, enum)
        if set(vals) != set(names):
            fail(f"{enum}: enumerators {sorted(set(vals) ^ set(names))} have no name or no value")
        return {vals[k]: re.sub(r"\W", "_", names[k]) for k in vals}

    faults = dict((int(enum_values(fault_src, "FaultCode")[k]), name)
                  for k, name in re.findall(r"\{FaultCode::(k\w+), \"(\w+)\"", fault_src))
    return {
        "mode": table("Mode", mode_src, mode_src),
        "fault_code": faults,
        "command": table("Command", proto_src, proto_src),
        "result": table("RefusalReason", proto_src, proto_src),
    }


def main():
    path, source_dir = sys.argv[1], sys.argv[2]
    messages, values, float_signals = parse(path)
    if len(messages) < 12:
        fail(f"{len(messages)} messages, expected the protocol's 12")
    check_signals(messages, float_signals)
    by_name = {}
    for (mid, sig), table in values.items():
        if mid not in messages or sig not in messages[mid]["signals"]:
            fail(f"VAL_ {mid} {sig}: no such signal")
        s = messages[mid]["signals"][sig]
        for v in table:
            phys = v * s["factor"] + s["offset"]
            if not s["min"] <= phys <= s["max"]:
                fail(f"VAL_ {mid} {sig}: value {v} outside the signal's range")
        by_name.setdefault(sig, []).append(table)
    want = source_names(source_dir)
    for sig, names in want.items():
        if sig not in by_name:
            fail(f"no value table for '{sig}'")
        for table in by_name[sig]:
            if table != names:
                fail(f"value table of '{sig}' is {table}, the firmware's names are {names}")
    n_signals = sum(len(m["signals"]) for m in messages.values())
    print(f"check_dbc: {path}: {len(messages)} messages, {n_signals} signals encodable over their stated ranges, "
          f"{len(values)} value tables ({', '.join(sorted(want))} equal to the firmware's names)")


main()
