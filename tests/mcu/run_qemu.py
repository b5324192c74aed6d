#!/usr/bin/env python3
"""tests/mcu/run_qemu.py: boot the STM32F405 self-test image in QEMU's netduinoplus2 with
-icount shift=0 (virtual time = 1 ns per guest instruction), under a hard timeout, write its log,
and check it: the image finished ("selftest: end", semihosting exit 0), no fault line, the
SysTick calibration shows icount is in effect (instructions per SysTick count = 1e9 / 168e6, QEMU's
fixed core clock, within 1 %), and instructions_per_cycle is under the target.
Usage: run_qemu.py QEMU ELF LOG [--timeout S] [--max-instructions N]"""
import argparse
import re
import subprocess
import sys

QEMU_CORE_HZ = 168_000_000  # hw/arm/netduinoplus2.c SYSCLK_FRQ, what SysTick counts at


def instructions_per_ns(console):
    """The node's nanoseconds are SysTick counts x 1e6 / (reload + 1) (the image's "tick:" line);
    SysTick counts at QEMU_CORE_HZ, and -icount shift=0 runs one instruction per ns of emulated
    time. None without the tick line."""
    tick = re.search(r"tick: hclk=(\d+) reload=(\d+)", console)
    return (int(tick.group(2)) + 1) / 1e6 * (1e9 / QEMU_CORE_HZ) if tick else None


def parse_args():
    """QEMU ELF LOG [--timeout S] [--max-instructions N]: shared with run_qemu_firmware.py."""
    ap = argparse.ArgumentParser()
    ap.add_argument("qemu")
    ap.add_argument("elf")
    ap.add_argument("log")
    ap.add_argument("--timeout", type=float, default=90.0)
    ap.add_argument("--max-instructions", type=int, default=50_000)
    ap.add_argument("--console-serial", type=int, default=0,
                    help="which of the SoC's UARTs is the console (0 USART1 ... 3 UART4)")
    return ap.parse_args()


def qemu_command(qemu, elf, semihosting, console_serial=0):
    """netduinoplus2, the console UART on stdio, -icount shift=0 (1 ns of virtual time per
    instruction). QEMU gives the SoC's UARTs the -serial devices in the order USART1, USART2,
    USART3, UART4, UART5, USART6 (hw/arm/stm32f405_soc.c), so UART4 is the fourth."""
    serials = ["-serial", "null"] * console_serial + ["-serial", "stdio"]
    return ([qemu, "-M", "netduinoplus2", "-nographic", "-monitor", "none"] + serials +
            (["-semihosting-config", "enable=on,target=native"] if semihosting else []) +
            ["-icount", "shift=0,sleep=off", "-kernel", elf])


def main():
    a = parse_args()
    cmd = qemu_command(a.qemu, a.elf, semihosting=True)
    try:
        proc = subprocess.run(cmd, stdin=subprocess.DEVNULL, capture_output=True, text=True,
                              errors="replace", timeout=a.timeout)
    except subprocess.TimeoutExpired as e:
        out = e.stdout.decode(errors="replace") if isinstance(e.stdout, bytes) else (e.stdout or "")
        open(a.log, "w").write(out)
        print(out)
        print(f"FAIL: qemu did not finish within {a.timeout:.0f} s (killed)")
        return 1
    out = proc.stdout
    open(a.log, "w").write(out)
    print(out, end="")
    if proc.stderr.strip():
        print("qemu stderr:", proc.stderr.strip())
    failures = []
    if proc.returncode != 0:
        failures.append(f"qemu exit status {proc.returncode} (semihosting exit code of the image)")
    if "selftest: end" not in out:
        failures.append("no 'selftest: end' line")
    for line in out.splitlines():
        if line.startswith("fault:"):
            failures.append(f"fault reported: {line}")
    m = re.search(r"calibration: loop_instructions=(\d+) systick_counts=(\d+)", out)
    if not m or int(m.group(2)) == 0:
        failures.append("no calibration line")
    else:
        ratio = int(m.group(1)) / int(m.group(2))
        expected = 1e9 / QEMU_CORE_HZ
        print(f"calibration: instructions_per_systick_count={ratio:.4f} (icount expects {expected:.4f})")
        if abs(ratio / expected - 1) > 0.01:
            failures.append(f"calibration ratio {ratio:.4f} != {expected:.4f}: -icount not in effect")
    m = re.search(r"^instructions_per_cycle=(\d+)$", out, re.M)
    if not m:
        failures.append("no instructions_per_cycle line")
    else:
        n = int(m.group(1))
        budget = QEMU_CORE_HZ // 1000
        print(f"instructions_per_cycle={n} (target < {a.max_instructions}, "
              f"{100.0 * n / budget:.1f} % of the 1 ms budget at 168 MHz)")
        if n >= a.max_instructions:
            failures.append(f"instructions_per_cycle={n} is not under {a.max_instructions}")
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
