#!/usr/bin/env python3
"""tests/mcu/check_soft_double.py: no double-precision arithmetic reachable from the MCU's cycle.
The Cortex-M4F's FPU is single precision: every double operation is a call into libgcc's soft-float
routines (__aeabi_d*, __adddf3, ...) or into libm's double functions (floor, rint, lround, ...),
tens to hundreds of instructions each. This reads the production ELF's disassembly
(arm-none-eabi-objdump -d), builds the call graph of direct branches (bl, b.w / b to another
function: calls and tail calls) and, for the indirect calls (blx rN), every function of every
vtable in the image (conservative: any virtual function may be the one called), and walks it from
the cycle's roots: the main loop's pass (MainLoop::run_once: the node's cycle, the watchdog feed,
the logging after it) and every interrupt handler in the vector table except reset (they run in
the middle of the cycle). Each branch from a reachable function to a soft-double routine is a
site. Prints the reachable functions with sites and their callers' chain, then the last line
  soft_double: sites_in_cycle=N functions=N reachable=N
and fails when N > --max-sites (0: none is allowed).
The walk does not enter the functions of NOT_IN_MOTION: work that the node refuses unless every
drive is disabled, once per host request, not per cycle. They are printed, with their reason, so
that the exemption is seen; each one is a known debt of the cycle (it still runs inside a pass).
Usage: check_soft_double.py OBJDUMP ELF [--max-sites N]"""
import argparse
import re
import struct
import subprocess
import sys

# libgcc's double-precision routines (ARM EABI names and the generic ones they alias) and libm's
# double functions the code could call (their float forms end in 'f').
SOFT_DOUBLE_PREFIXES = ("__aeabi_d", "__aeabi_f2d", "__aeabi_i2d", "__aeabi_ui2d", "__aeabi_l2d",
                        "__aeabi_ul2d")
SOFT_DOUBLE_GENERIC = re.compile(r"^__(add|sub|mul|div|neg|eq|ne|lt|le|gt|ge|unord|cmp)df[23]$|"
                                 r"^__(fix|fixuns)df[sd]i$|^__float(un)?[sd]idf$|^__(extendsfdf2|truncdfsf2)$")
LIBM_DOUBLE = {"floor", "ceil", "rint", "lrint", "llrint", "lround", "llround", "round", "trunc",
               "nearbyint", "sqrt", "sin", "cos", "tan", "asin", "acos", "atan", "atan2", "exp",
               "log", "log10", "pow", "fmod", "hypot", "cbrt", "modf", "frexp", "ldexp", "scalbn",
               "copysign", "fmax", "fmin", "remainder", "expm1", "log1p", "sincos"}

FUNC_RE = re.compile(r"^([0-9a-f]+) <([^>]+)>:$")
BRANCH_RE = re.compile(r"^\s*([0-9a-f]+):\s+(bl|blx|b|b\.w|b\.n|b[a-z]{2}(?:\.[wn])?)\s+([0-9a-f]+) <([^>+]+)(\+0x[0-9a-f]+)?>")
INDIRECT_RE = re.compile(r"^\s*[0-9a-f]+:\s+blx\s+(r\d+|ip|lr)\b")


def is_soft_double(name):
    return name.startswith(SOFT_DOUBLE_PREFIXES) or bool(SOFT_DOUBLE_GENERIC.match(name)) or name in LIBM_DOUBLE


def elf_symbols_and_reader(path):
    """(symbols: name -> (value, size), read(addr, n) -> bytes) from the ELF32 file itself."""
    data = open(path, "rb").read()
    if data[:4] != b"\x7fELF" or data[4] != 1:
        raise SystemExit("check_soft_double: %s is not an ELF32 file" % path)
    shoff, = struct.unpack_from("<I", data, 0x20)
    shentsize, shnum, shstrndx = struct.unpack_from("<HHH", data, 0x2E)
    sections = [struct.unpack_from("<IIIIIIIIII", data, shoff + i * shentsize) for i in range(shnum)]
    symbols = {}
    for s in sections:
        if s[1] != 2:  # SHT_SYMTAB
            continue
        strtab = sections[s[6]]
        for off in range(s[4], s[4] + s[5], 16):
            name_off, value, size, info, _, _ = struct.unpack_from("<IIIBBH", data, off)
            end = data.index(b"\0", strtab[4] + name_off)
            name = data[strtab[4] + name_off:end].decode()
            if name:
                symbols[name] = (value, size)
    loaded = [(s[3], s[5], s[4]) for s in sections if s[1] == 1 and s[3]]  # PROGBITS with address

    def read(addr, n):
        for base, size, off in loaded:
            if base <= addr and addr + n <= base + size:
                return data[off + addr - base:off + addr - base + n]
        return b""

    return symbols, read


# (mangled-name prefix, why it may use double): the only exemptions.
NOT_IN_MOTION = [
    ("_ZN3hip3app12ParamService7control",
     "the parameter record's commit (decode and physical checks in double) and erase: refused unless "
     "every drive is disabled (param_service.cpp), once per upload"),
]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("objdump")
    ap.add_argument("elf")
    ap.add_argument("--max-sites", type=int, default=0)
    ap.add_argument("--root", action="append", default=[],
                    help="mangled name of a root besides MainLoop::run_once and the handlers")
    a = ap.parse_args()

    text = subprocess.run([a.objdump, "-d", "--no-show-raw-insn", a.elf], check=True,
                          capture_output=True, text=True).stdout
    calls, sites, indirect = {}, {}, set()
    addr_to_func = {}
    func = None
    for line in text.splitlines():
        m = FUNC_RE.match(line)
        if m:
            func = m.group(2)
            addr_to_func[int(m.group(1), 16)] = func
            calls.setdefault(func, set())
            continue
        if func is None:
            continue
        b = BRANCH_RE.match(line)
        if b:
            target = b.group(4)
            if target == func:
                continue
            if is_soft_double(target):
                sites.setdefault(func, []).append(target)
            else:
                calls[func].add(target)
        elif INDIRECT_RE.match(line):
            indirect.add(func)

    symbols, read = elf_symbols_and_reader(a.elf)
    virtuals = set()
    for name, (value, size) in symbols.items():
        if not name.startswith("_ZTV"):
            continue
        raw = read(value, size)
        for (word,) in struct.iter_unpack("<I", raw[: len(raw) // 4 * 4]):
            f = addr_to_func.get(word & ~1)
            if f:
                virtuals.add(f)

    roots = [f for f in calls if re.match(r"_ZN3hip4port8MainLoop8run_onceEv$", f)] + a.root
    if not roots:
        print("FAIL: MainLoop::run_once not found in %s (inlined or renamed?)" % a.elf)
        return 1
    vec = symbols.get("g_vector_table") or symbols.get("_ZN3hip4port12g_vector_tableE")
    isr_section = read(0x08000000, 4 * 98)
    handlers = set()
    for i, (word,) in enumerate(struct.iter_unpack("<I", isr_section)):
        if i >= 2 and word & 1:  # [0] the stack top, [1] reset
            f = addr_to_func.get(word & ~1)
            if f:
                handlers.add(f)
    roots += sorted(handlers)
    del vec

    parent = {r: None for r in roots}
    queue = list(roots)
    exempt = {}
    while queue:
        f = queue.pop()
        why = next((w for prefix, w in NOT_IN_MOTION if f.startswith(prefix)), None)
        if why is not None:
            exempt[f] = why
            continue
        nxt = set(calls.get(f, ()))
        if f in indirect:
            nxt |= virtuals
        for g in nxt:
            if g not in parent:
                parent[g] = f
                queue.append(g)

    def demangle(names):
        out = subprocess.run([a.objdump.replace("objdump", "c++filt")], input="\n".join(names),
                             capture_output=True, text=True)
        return out.stdout.splitlines() if out.returncode == 0 else list(names)

    for f, why in sorted(exempt.items()):
        print("not walked (only while no drive is enabled): %s: %s" % (demangle([f])[0], why))
    bad = {f: s for f, s in sites.items() if f in parent and f not in exempt}
    total = sum(len(s) for s in bad.values())
    for f in sorted(bad, key=lambda f: -len(bad[f])):
        chain = []
        g = f
        while g is not None and len(chain) < 12:
            chain.append(g)
            g = parent[g]
        names = demangle(chain)
        print("%3d  %s  (%s)" % (len(bad[f]), names[0], ", ".join(sorted(set(bad[f])))))
        print("     via " + " <- ".join(names[1:]))
    print("roots: %s" % ", ".join(demangle(roots)))
    for fl in ([] if total <= a.max_sites else
               ["%d soft-float double call sites reachable from the cycle (at most %d allowed)" % (total, a.max_sites)]):
        print("FAIL:", fl)
    print("soft_double: sites_in_cycle=%d functions=%d reachable=%d" % (total, len(bad), len(parent)))
    return 0 if total <= a.max_sites else 1


if __name__ == "__main__":
    sys.exit(main())
