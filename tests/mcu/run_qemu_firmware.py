#!/usr/bin/env python3
"""tests/mcu/run_qemu_firmware.py: boot the STM32F405 production image (firmware_main.cpp: the
controller node on CAN1) in QEMU's netduinoplus2 with -icount shift=0 (1 ns of virtual time per
guest instruction) and check what the emulation can show. QEMU 7.2 models neither the RCC nor
bxCAN: the clock stays on HSI and CAN init times out (both logged, by design), so the master finds
no drives and the node keeps cycling in configuring. Asserted: the boot lines, the node built and
cycling (ALIVE_LINES alive lines with the cycle count growing), no missed ticks, no port fault,
the stack high-water mark under the reserve, and the idle cycle's cost under MAX_INSTRUCTIONS.
Reported: that cost per stage in instructions (the node's nanoseconds are SysTick ticks of the
logged reload; QEMU's SysTick counts at 168 MHz, so one count is 1e9 / 168e6 instructions).
Usage: run_qemu_firmware.py QEMU ELF LOG [--timeout S] [--max-instructions N]"""
import os
import re
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from run_qemu import QEMU_CORE_HZ, parse_args, qemu_command  # noqa: E402

ALIVE_LINES = 3
STACK_BYTES = 8192  # the linker script's stack reserve (stm32f405.ld)


def main():
    a = parse_args()
    cmd = qemu_command(a.qemu, a.elf, semihosting=False, console_serial=a.console_serial)
    proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, errors="replace")
    lines, alive = [], []
    t_end = time.monotonic() + a.timeout
    try:
        for line in proc.stdout:
            lines.append(line.rstrip("\n"))
            if line.startswith("firmware: alive "):
                alive.append(line)
            if len(alive) >= ALIVE_LINES or line.startswith("fault:") or time.monotonic() > t_end:
                break
    finally:
        proc.kill()
        proc.wait()
    out = "\n".join(lines)
    open(a.log, "w").write(out + "\n")
    print(out)
    failures = []
    for want in ("hipjoint stm32f405 firmware", "board: ", "can: bxcan1 init=", "node: period_us=1000",
                 "tick: hclk=", "watchdog: iwdg timeout_ms=",
                 # the production image with the compiled-in rig's incremental encoders
                 "homing: required (incremental encoders)"):
        if want not in out:
            failures.append("no '%s' line" % want)
    for line in lines:
        if line.startswith("fault:"):
            failures.append("fault reported: " + line)
    if len(alive) < ALIVE_LINES:
        failures.append("%d alive lines within %.0f s (want %d): the node did not keep cycling"
                        % (len(alive), a.timeout, ALIVE_LINES))
    else:
        cycles = [int(re.search(r"cycles=(\d+)", l).group(1)) for l in alive]
        if cycles != sorted(cycles) or len(set(cycles)) != len(cycles):
            failures.append("cycle counts not increasing: %s" % cycles)
        last = alive[-1]
        missed = int(re.search(r"missed_ticks=(\d+)", last).group(1))
        if missed:
            failures.append("%d ticks missed (a cycle longer than the period)" % missed)
        # The watchdog budget the image states (watchdog_budget.hpp) against what it measured:
        # feed to feed, and the logging after each feed. Figures are in the node's microseconds
        # (ticks of the logged reload), so they compare with the budget in periods.
        wd = re.search(r"watchdog: iwdg timeout_ms=(\d+) shortest_us=(\d+) feed_gap_budget_us=(\d+) "
                       r"log_budget_us=(\d+)", out)
        gap = int(re.search(r"feed_gap_max_us=(\d+)", last).group(1))
        log_max = int(re.search(r"log_us_max=(\d+)", last).group(1))
        dropped = int(re.search(r"log_dropped=(\d+)", last).group(1))
        if not wd:
            failures.append("no watchdog budget line")
        else:
            shortest, budget, log_budget = int(wd.group(2)), int(wd.group(3)), int(wd.group(4))
            print("watchdog: feed gap max %d us (budget %d us, shortest IWDG timeout %d us); logging "
                  "after a feed max %d us (budget %d us)" % (gap, budget, shortest, log_max, log_budget))
            if gap >= budget:
                failures.append("feed gap %d us not under the budget %d us" % (gap, budget))
            if log_max >= log_budget:
                failures.append("logging after a feed took %d us, not under %d us" % (log_max, log_budget))
            if budget >= shortest:
                failures.append("budget %d us not under the shortest timeout %d us" % (budget, shortest))
        if dropped:
            failures.append("%d log lines dropped with an instantaneous UART" % dropped)
        stack = int(re.search(r"stack_high_water_bytes=(\d+)", last).group(1))
        print("stack high-water mark %d of %d bytes" % (stack, STACK_BYTES))
        if stack >= STACK_BYTES:
            failures.append("stack high-water mark %d >= %d" % (stack, STACK_BYTES))
        tick = re.search(r"tick: hclk=(\d+) reload=(\d+)", out)
        if tick:
            insn_per_ns = (int(tick.group(2)) + 1) / 1e6 * (1e9 / QEMU_CORE_HZ)
            total = 0.0
            parts = []
            for stage in ("receive", "control", "transmit", "host"):
                ns = int(re.search(stage + r"_ns_mean=(\d+)", last).group(1))
                mx = int(re.search(stage + r"_ns_max=(\d+)", last).group(1))
                total += ns * insn_per_ns
                parts.append("%s %.0f (max %.0f)" % (stage, ns * insn_per_ns, mx * insn_per_ns))
            print("idle cycle (configuring, no drives): %.0f instructions mean: %s; %.1f %% of the 1 ms "
                  "budget at 168 MHz" % (total, ", ".join(parts), 100.0 * total / (QEMU_CORE_HZ / 1000)))
            if total >= a.max_instructions:
                failures.append("idle cycle %.0f instructions, not under %d" % (total, a.max_instructions))
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
