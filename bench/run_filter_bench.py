#!/usr/bin/env python3
"""Instructions per 6-axis filter update on Cortex-M0 and Cortex-M4F, and code size (make bench-filter)."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import armcount  # noqa: E402

NS = 2000
KINDS = {10000: "imuq_ahrs_update_raw_q16", 20000: "imuq_ahrs_update_q16 (rate25, g)",
         30000: "imuq_ahrs_update_raw_f32", 40000: "imuq_ahrs_update_f32 (rad/s, g)"}
TARGETS = (("m0", "m0"), ("m4", "m4f"), ("m7", "m7"), ("m33", "m33"))  # Unicorn model, build dir
OBJS = ("ahrs", "ahrs_q16", "integrate_q16", "sensor", "ahrs_f32", "integrate_f32", "sensor_f32")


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
    print("Code size (text bytes, -Os):")
    for o in OBJS:
        print(f"  {o + '.o':20} M0 {text_size(build / 'm0' / (o + '.o')):6d}   M4F {text_size(build / 'm4f' / (o + '.o')):6d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
