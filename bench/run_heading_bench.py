#!/usr/bin/env python3
"""Instructions per 9-axis update (6-axis update + a magnetometer sample every 10th) on Cortex-M0 / M4F / M7 /
M33, the heading module's share, the 9-axis quaternion, stack, and code size (make bench-heading)."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import armcount  # noqa: E402

NS, MAG_EVERY = 2000, 10
KINDS = {10000: "9-axis update, Q16 (raw + mag/10)", 20000: "imuq_heading_get_quat_q16",
         30000: "9-axis update, float (raw + mag/10)", 40000: "imuq_heading_get_quat_f32"}
TARGETS = (("m0", "m0"), ("m4", "m4f"), ("m7", "m7"), ("m33", "m33"))
OBJS = ("heading", "heading_q16", "heading_f32", "magcal_q16", "magcal_f32")


def text_size(obj: Path) -> int:
    out = subprocess.run(["arm-none-eabi-size", "-B", str(obj)], capture_output=True, text=True).stdout
    return int(out.splitlines()[1].split()[0])


def main() -> int:
    build = Path(sys.argv[1])
    print(f"Executed instructions (Unicorn, -Os, default settings; {NS} consecutive updates of bench/motion_table.h"
          f" at 1 kHz, a magnetometer sample on every {MAG_EVERY}th: the Earth's field through the filter's attitude)"
          "; stack: the deepest, bytes below the caller's stack pointer")
    print(f"{'entry':38} {'target':6} {'mean':>6} {'min':>6} {'max':>6} {'mag mean':>8} {'mag max':>8} {'stack':>6}")
    for cpu, tag in TARGETS:
        counts, stack = armcount.profile(str(build / f"bench/{tag}/heading_bench.elf"), cpu)
        overhead, mark_stack = counts[0], stack[0]
        for base, name in KINDS.items():
            per = [counts[base + i] - overhead for i in range(NS)]
            mag = [per[i] for i in range(NS) if i % MAG_EVERY == 0]
            deep = max(stack[base + i] for i in range(NS)) - mark_stack
            mm = f"{sum(mag) / len(mag):8.0f} {max(mag):8d}" if base in (10000, 30000) else f"{'':8} {'':8}"
            print(f"{name:38} {tag.upper():6} {sum(per) / NS:6.0f} {min(per):6d} {max(per):6d} {mm} {deep:6d}")
    print("Code size (text bytes, -Os; the 9-axis part, linked only when used):")
    for o in OBJS:
        print(f"  {o + '.o':20} M0 {text_size(build / 'm0' / (o + '.o')):6d}   M4F {text_size(build / 'm4f' / (o + '.o')):6d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
