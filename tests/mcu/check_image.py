#!/usr/bin/env python3
"""tests/mcu/check_image.py: flash and RAM use of the STM32F405 image (arm-none-eabi-size -A), the
BIN next to it, the limits (flash < 256 KB, RAM < 64 KB, RAM counting .data + .bss + the stack
reserve), the stack frames of the control cycle from the -fstack-usage (.su) files, and the
cycle's worst-case stack from GCC's call graph (-fcallgraph-info=su, .ci files): the deepest chain
of static frames below control_tick, plus SysTick_Handler's frame and the exception entry's
extended (FPU) frame of 26 words. It must fit the stack reserve.
--sizes-only checks flash and RAM alone (the production image: its cycle runs in the main loop,
not below control_tick; its stack is measured at run time, tests/mcu/run_qemu_firmware.py).
Usage: check_image.py SIZE ELF BUILD_DIR [--flash-limit B] [--ram-limit B] [--sizes-only]"""
import argparse
import os
import re
import subprocess
import sys

FLASH_SECTIONS = {".isr_vector", ".text", ".ARM.exidx", ".data"}
RAM_SECTIONS = {".data", ".bss", ".stack"}
# Functions on the path SysTick -> control cycle (demangled names as GCC writes them in .su).
CYCLE_PATTERNS = ["SysTick_Handler", "control_tick", "run_cycle", "Controller",
                  "::step", "inverse_kinematics", "jacobians", "theta_rate", "theta_accel",
                  "motor_torques", "link_torques", "body_motions", "constraint_gradients",
                  "Pid<", "RateFilter<"]


EXCEPTION_FRAME_BYTES = 26 * 4  # r0-r3, r12, lr, pc, xpsr + s0-s15, fpscr, reserved (FPU on)


def cycle_stack_from_callgraph(build_dir, failures):
    """Deepest static stack below control_tick in the union of all .ci call graphs."""
    node_re = re.compile(r'node: \{ title: "([^"]+)" label: "([^"]*)"')
    edge_re = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')
    frame, label, edges, kind = {}, {}, {}, {}
    found = False
    for root, _, files in os.walk(build_dir):
        for f in files:
            if not f.endswith(".ci"):
                continue
            found = True
            text = open(os.path.join(root, f), errors="replace").read()
            for title, lab in node_re.findall(text):
                m = re.search(r"\\n(\d+) bytes \((\w+)", lab)
                if m:
                    frame[title] = max(frame.get(title, 0), int(m.group(1)))
                    if m.group(2) != "static":
                        kind[title] = m.group(2)
                label[title] = lab.split("\\n")[0]
            for src, dst in edge_re.findall(text):
                edges.setdefault(src, set()).add(dst)
    if not found:
        failures.append("no .ci call-graph files (-fcallgraph-info=su missing from the toolchain?)")
        return None
    roots = [t for t in label if "control_tick" in label[t]]
    if not roots:
        failures.append("control_tick not found in the call graph")
        return None
    unknown = set()
    memo = {}

    def deepest(n, stack):
        if n in memo:
            return memo[n]
        if n in stack:
            failures.append(f"recursion in the cycle through {label.get(n, n)}")
            return 0, [n]
        if n not in frame:
            unknown.add(label.get(n, n))  # a library function without a .ci (libm, libc)
        best, path = 0, []
        for m in edges.get(n, ()):
            d, p = deepest(m, stack | {n})
            if d > best:
                best, path = d, p
        memo[n] = (frame.get(n, 0) + best, [n] + path)
        return memo[n]

    depth, path = deepest(roots[0], frozenset())
    reach, todo = set(), [roots[0]]
    while todo:
        n = todo.pop()
        if n not in reach:
            reach.add(n)
            todo.extend(edges.get(n, ()))
    for n in sorted(reach & set(kind)):
        failures.append(f"{kind[n]} stack frame in the cycle: {label.get(n, n)}")
    handler = max((frame[t] for t in label if label[t].startswith("void SysTick_Handler")), default=0)
    total = depth + handler + EXCEPTION_FRAME_BYTES
    print("deepest call chain of the cycle (static frames from the call graph):")
    for n in path:
        print(f"  {frame.get(n, 0):6d}  {label.get(n, n)[:130]}")
    print(f"  + SysTick_Handler frame {handler} B + exception entry (FPU frame) {EXCEPTION_FRAME_BYTES} B")
    if unknown:
        print("  library leaves without frame data (newlib, small): " + ", ".join(sorted(unknown)[:12]))
    print(f"cycle_stack_bytes={total}")
    return total


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("size")
    ap.add_argument("elf")
    ap.add_argument("build_dir")
    ap.add_argument("--flash-limit", type=int, default=256 * 1024)
    ap.add_argument("--ram-limit", type=int, default=64 * 1024)
    ap.add_argument("--sizes-only", action="store_true")
    a = ap.parse_args()
    failures = []
    if not os.path.isfile(a.elf):
        print(f"FAIL: {a.elf} does not exist (build the host tree: it builds the image)")
        return 1
    binfile = os.path.splitext(a.elf)[0] + ".bin"
    if not os.path.isfile(binfile) or os.path.getsize(binfile) == 0:
        failures.append(f"{binfile} missing or empty")
    print(subprocess.run([a.size, a.elf], capture_output=True, text=True, check=True).stdout, end="")
    sysv = subprocess.run([a.size, "-A", a.elf], capture_output=True, text=True, check=True).stdout
    sections = {}
    for line in sysv.splitlines():
        parts = line.split()
        if len(parts) >= 3 and parts[0].startswith(".") and parts[1].isdigit():
            sections[parts[0]] = int(parts[1])
    flash = sum(v for k, v in sections.items() if k in FLASH_SECTIONS)
    ram = sum(v for k, v in sections.items() if k in RAM_SECTIONS)
    print(f"flash_bytes={flash} (limit {a.flash_limit}) ram_bytes={ram} (limit {a.ram_limit}; "
          f"data {sections.get('.data', 0)} + bss {sections.get('.bss', 0)} + stack {sections.get('.stack', 0)})")
    if flash >= a.flash_limit:
        failures.append(f"flash {flash} B not under {a.flash_limit} B")
    if ram >= a.ram_limit:
        failures.append(f"RAM {ram} B not under {a.ram_limit} B")
    if binfile and os.path.isfile(binfile):
        print(f"bin_bytes={os.path.getsize(binfile)}")
    if a.sizes_only:
        for f in failures:
            print("FAIL:", f)
        return 1 if failures else 0

    frames = []
    for root, _, files in os.walk(a.build_dir):
        for f in files:
            if f.endswith(".su"):
                for line in open(os.path.join(root, f), errors="replace"):
                    m = re.match(r"(.*)\t(\d+)\t(\S+)", line.rstrip("\n"))
                    if m:
                        frames.append((m.group(1), int(m.group(2)), m.group(3)))
    if not frames:
        failures.append("no .su files found (-fstack-usage missing from the toolchain flags?)")
    cycle = [fr for fr in frames if any(p in fr[0] for p in CYCLE_PATTERNS)]
    cycle.sort(key=lambda fr: -fr[1])
    print("stack frames on the control-cycle path (.su: function, bytes, kind):")
    for name, size, kind in cycle[:15]:
        print(f"  {size:6d} {kind:8s} {name.split(':', 3)[-1][:140]}")
    dynamic = [fr for fr in cycle if "dynamic" in fr[2]]
    if dynamic:
        failures.append("dynamic stack use in the cycle: " + ", ".join(fr[0] for fr in dynamic))
    worst = cycle_stack_from_callgraph(a.build_dir, failures)
    if worst is not None and worst >= sections.get(".stack", 0):
        failures.append(f"cycle stack {worst} B does not fit the {sections.get('.stack', 0)} B stack")
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
