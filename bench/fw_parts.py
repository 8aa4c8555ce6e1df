#!/usr/bin/env python3
"""Where the flash and RAM of firmware images go: symbol sizes (arm-none-eabi-nm -S -l, the source file from the
debug info) summed by part of the project, as a markdown table (stdlib only).

Usage: fw_parts.py ELF [ELF ...]
Flash = code + read-only data + initialised data; RAM = initialised data + zeroed data + what a reset keeps
(.noinit, the QEMU boards' simulated chip) (the stack is its own
section: it is reported apart). What no symbol covers (alignment, literal pools between functions) is "other".
"""
from __future__ import annotations

import subprocess
import sys
from collections import defaultdict
from pathlib import Path
from typing import Dict, List, Tuple

PARTS: List[Tuple[str, str]] = [  # (path fragment, part), first match wins
    ("lib/src/frame.c", "wire codec (lib frame.c)"),
    ("lib/src/heading", "heading (lib, 9-axis)"),
    ("lib/src/magcal", "magnetometer calibration (lib)"),
    ("lib/src/", "filter and maths (lib)"),
    ("firmware/app/", "application (app, link)"),
    ("firmware/drivers/qmc5883l", "QMC5883L driver"),
    ("firmware/drivers/", "MPU-6050 driver"),
    ("firmware/sim/qmc5883l", "simulated QMC5883L (QEMU only)"),
    ("firmware/sim/", "simulated MPU-6050 (QEMU only)"),
    ("firmware/", "board, start-up, HAL"),
]
RUNTIME = "C runtime (libgcc, newlib)"


def sections(elf: str) -> Dict[str, int]:
    out = subprocess.run(["arm-none-eabi-size", "-A", elf], capture_output=True, text=True, check=True).stdout
    sizes: Dict[str, int] = {}
    for line in out.splitlines():
        f = line.split()
        if len(f) >= 2 and f[0].startswith(".") and f[1].isdigit():
            sizes[f[0]] = int(f[1])
    return sizes


def parts(elf: str) -> Tuple[Dict[str, int], Dict[str, int], Dict[str, int]]:
    out = subprocess.run(["arm-none-eabi-nm", "-S", "-l", elf], capture_output=True, text=True, check=True).stdout
    flash: Dict[str, int] = defaultdict(int)
    ram: Dict[str, int] = defaultdict(int)
    for line in out.splitlines():
        f = line.split()
        if len(f) < 4 or len(f[1]) == 1 or f[2] in ("N", "n", "a", "A"):
            continue  # no size (a label), or debugging / absolute symbols
        size, kind = int(f[1], 16), f[2]
        where = f[4] if len(f) > 4 else ""
        part = next((name for frag, name in PARTS if frag in where), RUNTIME)
        if kind in "TtWwRrVv":
            flash[part] += size
        if kind in "Dd":
            flash[part] += size
            ram[part] += size
        if kind in "BbCc":
            ram[part] += size
    return flash, ram, sections(elf)


def main() -> int:
    elfs = sys.argv[1:]
    if not elfs:
        print(__doc__, file=sys.stderr)
        return 2
    for elf in elfs:
        flash, ram, sec = parts(elf)
        f_total = sum(sec.get(s, 0) for s in (".isr_vector", ".text", ".ARM.exidx", ".data"))
        r_total = sec.get(".data", 0) + sec.get(".bss", 0) + sec.get(".noinit", 0)
        board = f"{Path(elf).parent.name}/{Path(elf).name}"
        print(f"\n{board}: flash {f_total} B, RAM {r_total + sec.get('.stack', 0)} B "
              f"(data + bss + noinit {r_total} B, stack {sec.get('.stack', 0)} B)\n")
        print("| part | flash (B) | RAM (B) |")
        print("|------|-----------|---------|")
        names = [name for _, name in PARTS] + [RUNTIME]
        for name in names:
            if flash.get(name) or ram.get(name):
                print(f"| {name} | {flash.get(name, 0)} | {ram.get(name, 0)} |")
        print(f"| other (alignment, literal pools) | {f_total - sum(flash.values())} | "
              f"{r_total - sum(ram.values())} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
