#!/usr/bin/env python3
"""tests/mcu/check_flash_image.py: the production image of one board against that board's memory
map (firmware/port/stm32f405/board.hpp and boards/BOARD.hpp: flash and SRAM origin and size) and
the linker script, and `scripts/hip flash --dry-run` against the image. Checked:
- the linker script's FLASH and SRAM regions are the board's;
- every loadable segment lies in the board's flash (its load address), the lowest at the origin;
- the vector table is at the flash origin: word 0 (initial SP) is __stack_top, inside SRAM and
  8-byte aligned; word 1 is Reset_Handler with the Thumb bit, and the ELF's entry; every other
  vector is 0 (the reserved slots) or a Thumb address inside the image; CAN1's and the console's
  vectors are their handlers, not Default_Handler;
- the BIN is exactly the flash image from the origin (its first words are the vector table);
- the dry run prints, for each tool, the write command with that BIN and the origin, and a backup
  read of the whole flash; an unknown board is one line on stderr and exit code 2.
Usage: check_flash_image.py NM READELF ELF SOURCE_DIR BUILD_DIR BOARD"""
import os
import re
import struct
import subprocess
import sys

DEFAULTS = {"flash_origin": 0x08000000, "flash_bytes": None, "sram_origin": None, "sram_bytes": None}


def cxx_int(expr):
    expr = expr.replace("'", "").rstrip("uU")
    m = re.fullmatch(r"(\w+)u?\s*\*\s*(\w+)u?", expr)
    if m:
        return int(m.group(1).rstrip("uU"), 0) * int(m.group(2).rstrip("uU"), 0)
    return int(expr, 0)


def board_memory(src, board):
    """The Board struct's defaults, overridden by the board's designated initialisers."""
    mem = {}
    base = open(os.path.join(src, "firmware/port/stm32f405/board.hpp")).read()
    for key in ("flash_origin", "flash_bytes", "sram_origin", "sram_bytes"):
        m = re.search(r"std::uint32_t %s = ([^;]+);" % key, base)
        mem[key] = cxx_int(m.group(1).strip())
    text = open(os.path.join(src, "firmware/port/stm32f405/boards/%s.hpp" % board)).read()
    for key in mem:
        m = re.search(r"\.%s = ([^,]+)," % key, text)
        if m:
            mem[key] = cxx_int(m.group(1).strip())
    return mem


def linker_regions(src):
    text = open(os.path.join(src, "firmware/port/stm32f405/stm32f405.ld")).read()
    out = {}
    for name, origin, length in re.findall(r"(\w+)\s*\([rwx]+\)\s*:\s*ORIGIN = (\w+), LENGTH = (\w+)", text):
        n = int(length[:-1]) * 1024 if length.endswith("K") else int(length, 0)
        out[name] = (int(origin, 0), n)
    return out


def main():
    nm, readelf, elf, src, build, board = sys.argv[1:7]
    failures = []
    mem = board_memory(src, board)
    flash0, flash_n = mem["flash_origin"], mem["flash_bytes"]
    sram0, sram_n = mem["sram_origin"], mem["sram_bytes"]
    print("board %s: flash 0x%08x + %d, SRAM 0x%08x + %d" % (board, flash0, flash_n, sram0, sram_n))
    ld = linker_regions(src)
    if ld.get("FLASH") != (flash0, flash_n):
        failures.append("linker script FLASH %s is not the board's" % (ld.get("FLASH"),))
    if ld.get("SRAM") != (sram0, sram_n):
        failures.append("linker script SRAM %s is not the board's" % (ld.get("SRAM"),))

    syms = {}
    for line in subprocess.run([nm, elf], capture_output=True, text=True, check=True).stdout.splitlines():
        parts = line.split()
        if len(parts) == 3:
            syms[parts[2]] = int(parts[0], 16)
    hdr = subprocess.run([readelf, "-hlW", elf], capture_output=True, text=True, check=True).stdout
    entry = int(re.search(r"Entry point address:\s+(0x[0-9a-f]+)", hdr).group(1), 16)
    segs = []
    for m in re.finditer(r"^\s+LOAD\s+(0x[0-9a-f]+) (0x[0-9a-f]+) (0x[0-9a-f]+) (0x[0-9a-f]+) (0x[0-9a-f]+)",
                         hdr, re.M):
        _, vaddr, paddr, filesz, memsz = (int(x, 16) for x in m.groups())
        if filesz:
            segs.append((paddr, filesz, vaddr))
    if not segs:
        failures.append("no loadable segment")
    for paddr, filesz, vaddr in segs:
        print("  load 0x%08x..0x%08x (runs at 0x%08x)" % (paddr, paddr + filesz, vaddr))
        if not (flash0 <= paddr and paddr + filesz <= flash0 + flash_n):
            failures.append("segment at 0x%08x+%d outside the board's flash" % (paddr, filesz))
    low = min(s[0] for s in segs) if segs else None
    end = max(s[0] + s[1] for s in segs) if segs else None
    if low != flash0:
        failures.append("image starts at 0x%08x, not the flash origin 0x%08x" % (low or 0, flash0))
    table = syms.get("g_vector_table", syms.get("_ZL14g_vector_table"))  # internal linkage: mangled
    if table != flash0:
        failures.append("vector table at %s, not 0x%08x" % (hex(table or 0), flash0))

    binfile = os.path.abspath(os.path.splitext(elf)[0] + ".bin")
    data = open(binfile, "rb").read()
    if end is not None and len(data) != end - flash0:
        failures.append("BIN is %d bytes, the image spans %d" % (len(data), end - flash0))
    words = struct.unpack("<98I", data[:98 * 4])
    sp, reset = words[0], words[1]
    print("  initial SP 0x%08x, reset 0x%08x, entry 0x%08x, bin %d bytes" % (sp, reset, entry, len(data)))
    if sp != syms.get("__stack_top") or not (sram0 < sp <= sram0 + sram_n) or sp % 8:
        failures.append("initial SP 0x%08x: not __stack_top inside SRAM, 8-aligned" % sp)
    if reset != (syms.get("Reset_Handler", 0) | 1) or (entry | 1) != reset:
        failures.append("reset vector 0x%08x is not Reset_Handler|1 = the entry" % reset)
    reserved = {7, 8, 9, 10, 13}
    for i, w in enumerate(words[1:], start=1):
        if i in reserved:
            if w != 0:
                failures.append("reserved vector %d is 0x%08x" % (i, w))
        elif not (w & 1 and flash0 <= w < flash0 + len(data)):
            failures.append("vector %d = 0x%08x: not a Thumb address in the image" % (i, w))
    for name, irq in (("CAN1_TX_IRQHandler", 19), ("CAN1_RX0_IRQHandler", 20), ("USART1_IRQHandler", 37),
                      ("UART4_IRQHandler", 52), ("SysTick_Handler", -1)):
        if words[16 + irq] != (syms.get(name, 0) | 1) or syms.get(name) == syms.get("Default_Handler"):
            failures.append("vector of %s is 0x%08x" % (name, words[16 + irq]))

    hip = os.path.join(src, "scripts/hip")
    env = dict(os.environ, HIP_BUILD_DIR=build)
    expected = {
        "st-flash": ("st-flash read ", "st-flash --reset write %s 0x%08x" % (binfile, flash0)),
        "openocd": ("openocd -f interface/stlink.cfg -f target/stm32f4x.cfg -c 'init; reset halt; dump_image ",
                    "openocd -f interface/stlink.cfg -f target/stm32f4x.cfg -c 'program %s 0x%08x verify reset exit'"
                    % (binfile, flash0)),
        "dfu-util": ("dfu-util -d 0483:df11 -a 0 -s 0x%08x:0x%x -U " % (flash0, flash_n),
                     "dfu-util -d 0483:df11 -a 0 -s 0x%08x:leave -D %s" % (flash0, binfile)),
    }
    for tool, (read_prefix, write_line) in expected.items():
        r = subprocess.run(["bash", hip, "flash", "--board", board, "--tool", tool, "--dry-run"], env=env,
                           capture_output=True, text=True)
        lines = r.stdout.splitlines()
        print("  dry run, %s:" % tool)
        for line in lines:
            print("    " + line)
        if r.returncode != 0 or len(lines) != 2:
            failures.append("dry run with %s: exit %d, %d lines" % (tool, r.returncode, len(lines)))
            continue
        if not lines[0].startswith(read_prefix) or ("/out/flash-backup/%s-" % board) not in lines[0]:
            failures.append("dry run with %s: backup line %r" % (tool, lines[0]))
        if tool == "st-flash" and not lines[0].endswith(" 0x%08x 0x%x" % (flash0, flash_n)):
            failures.append("dry run with st-flash: backup does not read the whole flash: %r" % lines[0])
        if lines[1] != write_line:
            failures.append("dry run with %s: %r, want %r" % (tool, lines[1], write_line))
    r = subprocess.run(["bash", hip, "flash", "--board", "no_such_board", "--dry-run"], env=env,
                       capture_output=True, text=True)
    if r.returncode != 2 or len(r.stderr.splitlines()) != 1 or r.stdout:
        failures.append("unknown board: exit %d, stderr %r" % (r.returncode, r.stderr))
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
