"""make bench-avr: the AVR figures of docs/PERFORMANCE.md (AVR): cycles per filter update on the ATmega328P core in
simavr (tests/avr/simavr_run.c: mean and worst, the Q16 and float twins), the flash and static RAM of the Arduino
sketches (avr-size), and their stack high-water marks running in simavr against the simulated MPU-6050
(tests/avr/simavr_board.c). Writes build/bench/avr.md and prints it. Usage: avr_bench.py BUILD_DIR"""
from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import threading
import tty
from pathlib import Path
from typing import Dict, List, Tuple

HZ = 16_000_000
UNO_FLASH, UNO_RAM, UNO_STACK = 32_256, 1_536, 2_048  # the bootloader's 512 B left; issue 21's budgets


def sizes(elf: Path) -> Tuple[int, int]:
    """(flash = text + data, static RAM = data + bss) of an AVR ELF."""
    out = subprocess.run(["avr-size", str(elf)], capture_output=True, text=True, check=True).stdout.splitlines()
    text, data, bss = (int(v) for v in out[1].split()[:3])
    return text + data, data + bss


def filter_cycles(build: Path, arith: str) -> Dict:
    js = build / "bench" / f"avr-filter-{arith}.json"
    js.parent.mkdir(parents=True, exist_ok=True)
    r = subprocess.run([str(build / "avr" / "simavr_run"), "--core", "atmega1284p", "filter", arith,
                        str(build / "avr" / f"filter-{arith}.elf"), str(js)], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"avr_bench: simavr_run filter {arith} failed ({r.returncode}): {r.stdout}{r.stderr}")
    return json.loads(js.read_text())


def board_stack(build: Path, elf: Path, mcu: str, seconds: float) -> int:
    """Stack high-water mark of a sketch run for `seconds` of simulated time (its UART drained)."""
    p = subprocess.Popen([str(build / "avr" / "simavr_board"), "--mcu", mcu, "--seconds", str(seconds), str(elf)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.stdout is not None
    pty = ""
    for line in p.stdout:
        if line.startswith("pty "):
            pty = line.split()[1]
            break
    stop = threading.Event()

    def drain() -> None:
        fd = os.open(pty, os.O_RDONLY | os.O_NOCTTY | os.O_NONBLOCK)
        tty.setraw(fd)  # no echo of the board's bytes back into its receiver
        try:
            while not stop.is_set():
                try:
                    os.read(fd, 4096)
                except BlockingIOError:
                    stop.wait(0.01)
                except OSError:
                    return
        finally:
            os.close(fd)

    t = threading.Thread(target=drain, daemon=True)
    if pty:
        t.start()
    out, err = p.communicate(timeout=600)
    stop.set()
    m = re.search(r"stack high-water mark (\d+) B", out)
    if p.returncode != 0 or not m:
        sys.exit(f"avr_bench: simavr_board {elf.name} failed ({p.returncode}): {out}{err}")
    return int(m.group(1))


def main() -> None:
    build = Path(sys.argv[1])
    sk = build / "arduino" / "sketches"
    q16, f32 = filter_cycles(build, "q16"), filter_cycles(build, "f32")
    lines: List[str] = []
    lines.append("### Cycles per 6-axis and 9-axis update on the ATmega328P (simavr, 16 MHz; bench/motion_table.h, "
                 f"{q16['samples']} updates after {q16['settle']})\n")
    lines.append("| update | mean cycles | worst cycles | mean us | updates/s (mean) | updates/s (worst) | "
                 "equal to the host |")
    lines.append("|---|---:|---:|---:|---:|---:|---|")
    names = {"q16_raw": "imuq_ahrs_update_raw_q16 (MPU-6050 counts)", "q16": "imuq_ahrs_update_q16 (rate25, Q16 g)",
             "q16_mag": "9-axis: update_raw_q16 + imuq_heading_update_q16 on every 10th (100 Hz)",
             "f32_raw": "imuq_ahrs_update_raw_f32", "f32": "imuq_ahrs_update_f32 (rad/s, g)"}
    for res in (q16, f32):
        for k, e in res["entries"].items():
            same = "bit for bit" if e["quat_differ"] == 0 and e["flags_differ"] == 0 else \
                f"flags equal, quaternion within {e['max_abs_diff']:.2g}"
            lines.append(f"| {names[k]} | **{e['mean']:.0f}** | {e['worst']} | {e['mean'] / 16:.0f} | "
                         f"{HZ / e['mean']:.0f} | {HZ / e['worst']:.0f} | {same} |")
    lines.append(f"\nStack of the filter bench (the Q16 image: 6-axis and 9-axis): {q16['stack_bytes']} B; float: "
                 f"{f32['stack_bytes']} B.\n")
    lines.append("### Arduino sketches (arduino-mk, Arduino AVR core 1.8.7, avr-gcc 5.4 -Os)\n")
    lines.append("| sketch | board | flash B | static RAM B | stack B (simavr run) | fits |")
    lines.append("|---|---|---:|---:|---:|---|")
    rows = [("ImuqRollPitchYaw", "uno", "atmega328p", UNO_FLASH, UNO_RAM),
            ("ImuqRollPitchYaw", "mega", "atmega2560", 253_952, 8_192),
            ("ImuqStream", "mega", "atmega2560", 253_952, 8_192),
            ("ImuqStream", "uno-oversize", None, UNO_FLASH, UNO_RAM)]
    for name, board, mcu, fl_max, ram_max in rows:
        elf = sk / f"{name}-{board}" / f"{name}_.elf"
        fl, ram = sizes(elf)
        stack = board_stack(build, elf, mcu, 6.0) if mcu else None
        fits = fl <= fl_max and ram + (stack or 0) <= ram_max
        if board.startswith("uno"):
            fits = fl <= UNO_FLASH and ram <= UNO_RAM and (stack is not None and stack <= UNO_STACK)
        lines.append(f"| {name} | {board.replace('-oversize', ' (linked past 32 KB to measure)')} | {fl} | {ram} | "
                     f"{stack if stack is not None else 'n/a'} | {'yes' if fits else '**no**'} |")
    text = "\n".join(lines) + "\n"
    out = build / "bench" / "avr.md"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
    print(text)
    print(f"written to {out}")


if __name__ == "__main__":
    main()
