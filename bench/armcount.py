#!/usr/bin/env python3
"""Counts executed instructions of a Cortex-M bench ELF in Unicorn, between successive bench_mark(id) calls.

The image starts at its reset vector (word 1 of the vector table at address 0) and runs until bench_done().
count(elf) -> {id: instructions executed from the call of bench_mark(id) to the call of the next bench_mark},
the marker's own call overhead included (subtract an empty pair measured in the same run); profile(elf) also
gives {id: the deepest stack in that interval, bytes below the stack pointer at the bench_mark(id) call} (the
code between two marks is called from the same frame, so that is the stack of what it calls).
Usage: python bench/armcount.py ELF [--cpu m0|m3|m4|m7|m33]
"""
from __future__ import annotations

import argparse
import struct
import sys
from typing import Dict, Tuple

from elftools.elf.elffile import ELFFile
from unicorn import UC_ARCH_ARM, UC_HOOK_CODE, UC_MODE_MCLASS, UC_MODE_THUMB, Uc
from unicorn import arm_const

CPUS = {"m0": getattr(arm_const, "UC_CPU_ARM_CORTEX_M0", None),
        "m3": getattr(arm_const, "UC_CPU_ARM_CORTEX_M3", None),
        "m4": getattr(arm_const, "UC_CPU_ARM_CORTEX_M4", None),
        "m7": getattr(arm_const, "UC_CPU_ARM_CORTEX_M7", None),
        "m33": getattr(arm_const, "UC_CPU_ARM_CORTEX_M33", None)}
MAX_INSNS = 400_000_000


def _symbols(elf: ELFFile) -> Dict[str, int]:
    out: Dict[str, int] = {}
    for sec in elf.iter_sections():
        if sec.name == ".symtab":
            for s in sec.iter_symbols():
                if s.name:
                    out[s.name] = s["st_value"] & ~1
    return out


def count(path: str, cpu: str = "m4") -> Dict[int, int]:
    return profile(path, cpu)[0]


def profile(path: str, cpu: str = "m4") -> Tuple[Dict[int, int], Dict[int, int]]:
    with open(path, "rb") as fh:
        elf = ELFFile(fh)
        # load at the physical (load) address: the start-up code copies .data to RAM itself
        segs = [(seg["p_paddr"], seg.data()) for seg in elf.iter_segments() if seg["p_type"] == "PT_LOAD"]
        syms = _symbols(elf)
    uc = Uc(UC_ARCH_ARM, UC_MODE_THUMB | UC_MODE_MCLASS)
    model = CPUS.get(cpu)
    if model is not None:
        uc.ctl_set_cpu_model(model)
    uc.mem_map(0x00000000, 0x00100000)          # flash
    uc.mem_map(0x20000000, 0x00020000)          # RAM
    uc.mem_map(0xE0000000, 0x00100000)          # system control space (CPACR writes land here)
    for paddr, data in segs:
        uc.mem_write(paddr, data)
    sp, reset = struct.unpack("<II", bytes(uc.mem_read(0, 8)))
    if cpu in ("m4", "m7", "m33"):
        # Unicorn does not model the CPACR side effect: enable the FPU directly as the start-up code would.
        try:
            uc.reg_write(arm_const.UC_ARM_REG_CPACR, 0xF << 20)
        except Exception:
            pass
        try:
            uc.reg_write(arm_const.UC_ARM_REG_FPEXC, 0x40000000)
        except Exception:
            pass
    mark, done = syms["bench_mark"], syms["bench_done"]
    state = {"n": 0, "last_id": None, "last_n": 0, "sp0": 0, "spmin": 0}
    counts: Dict[int, int] = {}
    stack: Dict[int, int] = {}

    def close(mu) -> None:
        if state["last_id"] is not None:
            counts[state["last_id"]] = state["n"] - state["last_n"]
            stack[state["last_id"]] = state["sp0"] - state["spmin"]

    def hook(mu, address, size, _):
        spv = mu.reg_read(arm_const.UC_ARM_REG_SP)
        if address == mark:
            rid = mu.reg_read(arm_const.UC_ARM_REG_R0)
            close(mu)
            state["last_id"], state["last_n"] = rid, state["n"]
            state["sp0"] = state["spmin"] = spv
        elif address == done:
            close(mu)
            mu.emu_stop()
        elif spv < state["spmin"]:
            state["spmin"] = spv
        state["n"] += 1
        if state["n"] > MAX_INSNS:
            mu.emu_stop()

    uc.hook_add(UC_HOOK_CODE, hook)
    uc.reg_write(arm_const.UC_ARM_REG_SP, sp)
    uc.emu_start(reset | 1, 0xFFFFFFFF)
    if state["n"] > MAX_INSNS:
        raise RuntimeError(f"{path}: did not reach bench_done within {MAX_INSNS} instructions")
    return counts, stack


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("elf")
    ap.add_argument("--cpu", default="m4", choices=sorted(CPUS))
    a = ap.parse_args()
    for k, v in sorted(count(a.elf, a.cpu).items()):
        print(k, v)
    return 0


if __name__ == "__main__":
    sys.exit(main())
