#!/usr/bin/env python3
"""Instructions per 6-axis filter update on Cortex-M0, M4F, M7 and M33, the deepest stack (measured in Unicorn and
bounded from the image's machine code, bench/stack_usage.py) and the filter's linked code by source file (the
bench image; the qemu-m0 firmware image when built) (make bench-filter)."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import armcount  # noqa: E402
import stack_usage  # noqa: E402

NS = 2000
KINDS = {10000: "imuq_ahrs_update_raw_q16", 20000: "imuq_ahrs_update_q16 (rate25, g)",
         30000: "imuq_ahrs_update_raw_f32", 40000: "imuq_ahrs_update_f32 (rad/s, g)"}
TARGETS = (("m0", "m0"), ("m4", "m4f"), ("m7", "m7"), ("m33", "m33"))  # Unicorn model, build dir
OBJS = ("ahrs", "ahrs_q16", "integrate_q16", "sensor", "ahrs_f32", "integrate_f32", "sensor_f32")


ENTRIES = ("imuq_ahrs_update_raw_q16", "imuq_ahrs_update_q16", "imuq_ahrs_update_raw_f32", "imuq_ahrs_update_f32")
# the 6-axis filter's sources (the 9-axis heading module, heading*.c / magcal*.c, is listed apart)
FILTER_SRC = ("ahrs_q16.c", "ahrs_f32.c", "ahrs.c", "ahrs_core.h", "fixed.h", "f32_internal.h", "integrate_q16.c",
              "integrate_f32.c", "q16.c", "quat_q16.c", "quat_f32.c", "sensor.c", "sensor_f32.c")


def linked_by_source(elf: Path) -> dict:
    """code and read-only data of lib/src in a linked image, by the source file of each symbol (nm -l)"""
    out = subprocess.run(["arm-none-eabi-nm", "-S", "-l", str(elf)], capture_output=True, text=True).stdout
    by: dict = {}
    for line in out.splitlines():
        f = line.split()
        if len(f) < 5 or f[2] not in "TtRrWw" or "/lib/src/" not in f[4] and "/lib/include/" not in f[4]:
            continue
        src = f[4].split("/")[-1].split(":")[0]
        by[src] = by.get(src, 0) + int(f[1], 16)
    return by


def text_size(obj: Path) -> int:
    out = subprocess.run(["arm-none-eabi-size", "-B", str(obj)], capture_output=True, text=True).stdout
    return int(out.splitlines()[1].split()[0])


def main() -> int:
    build = Path(sys.argv[1])
    res = {}
    for cpu, tag in TARGETS:
        counts, stack = armcount.profile(str(build / f"bench/{tag}/filter_bench.elf"), cpu)
        overhead, mark_stack = counts[0], stack[0]
        res[tag] = {}
        for base in KINDS:
            per = [counts[base + i] - overhead for i in range(NS)]
            deep = max(stack[base + i] for i in range(NS)) - mark_stack
            res[tag][base] = (sum(per) / NS, min(per), max(per), deep)
    print(f"Executed instructions per filter update (Unicorn, -Os, default settings; {NS} consecutive updates of"
          " bench/motion_table.h at 1 kHz: twenty estimator and a hundred inclination blocks, every step of their"
          " deferred work included); stack: the deepest, bytes below the caller's stack pointer")
    print(f"{'update':34} {'target':6} {'mean':>6} {'min':>6} {'max':>6} {'max/mean':>8} {'stack':>6}")
    for base, name in KINDS.items():
        for _, tag in TARGETS:
            m, lo, hi, st = res[tag][base]
            print(f"{name:34} {tag.upper():6} {m:6.0f} {lo:6d} {hi:6d} {hi / m:8.2f} {st:6d}")
    q, f = res["m0"][10000][0], res["m0"][30000][0]
    print(f"M0: the Q16 update executes {f / q:.1f}x fewer instructions than the float build (soft float)")
    print("Deepest stack of each entry, bytes (bench/stack_usage.py: every path of the image's code, prologue frames"
          " and the call graph; the Unicorn column above is what the bench's input reaches):")
    for _, tag in TARGETS:
        for e, d, path, ind in stack_usage.report(str(build / f"bench/{tag}/filter_bench.elf"), list(ENTRIES)):
            print(f"  {tag.upper():4} {e:28} {d:5d}  {' -> '.join(path)}{' (indirect call)' if ind else ''}")
    images = [("bench image M0 (both twins linked)", build / "bench/m0/filter_bench.elf"),
              ("bench image M4F (both twins linked)", build / "bench/m4f/filter_bench.elf"),
              ("qemu-m0 firmware (Q16 twin)", build / "fw/qemu-m0/imuq.elf")]
    print("Linked code + read-only data of lib/ by source file, bytes (section GC: unused entries dropped):")
    for name, elf in images:
        if not elf.exists():
            continue
        by = linked_by_source(elf)
        filt = sum(v for k, v in by.items() if k in FILTER_SRC)
        rest = {k: v for k, v in by.items() if k not in FILTER_SRC}
        print(f"  {name}: 6-axis filter {filt} B (" + ", ".join(f"{k} {v}" for k, v in sorted(by.items(), key=lambda x: -x[1]) if k in FILTER_SRC) + ")"
              + (("; other lib: " + ", ".join(f"{k} {v}" for k, v in sorted(rest.items()))) if rest else ""))
    print("Code size (text bytes of the objects, -Os, before linking):")
    for o in OBJS:
        print(f"  {o + '.o':20} M0 {text_size(build / 'm0' / (o + '.o')):6d}   M4F {text_size(build / 'm4f' / (o + '.o')):6d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
