#!/usr/bin/env python3
"""tests/mcu/check_image.py: flash and RAM use of the STM32F405 image (arm-none-eabi-size -A), the
BIN next to it, the limits (flash < 256 KB, RAM < 64 KB, RAM counting .data + .bss + the stack
reserve), and the stack frames of the control cycle from the -fstack-usage (.su) files.
Usage: check_image.py SIZE ELF BUILD_DIR [--flash-limit B] [--ram-limit B]"""
import argparse
import os
import re
import subprocess
import sys

FLASH_SECTIONS = {".isr_vector", ".text", ".ARM.exidx", ".data"}
RAM_SECTIONS = {".data", ".bss", ".stack"}
# Functions on the path SysTick -> control cycle (demangled names as GCC writes them in .su).
CYCLE_PATTERNS = ["SysTick_Handler", "control_tick", "run_cycle", "ModelPidCycle", "Controller",
                  "::step", "inverse_kinematics", "jacobians", "theta_rate", "theta_accel",
                  "motor_torques", "link_torques", "body_motions", "constraint_gradients",
                  "Pid<", "RateFilter<"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("size")
    ap.add_argument("elf")
    ap.add_argument("build_dir")
    ap.add_argument("--flash-limit", type=int, default=256 * 1024)
    ap.add_argument("--ram-limit", type=int, default=64 * 1024)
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
    total = sum(fr[1] for fr in cycle)
    print(f"cycle_stack_frames_sum_bytes={total} (every cycle frame summed: an upper bound on the "
          f"call chain, which never holds all of them at once)")
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
