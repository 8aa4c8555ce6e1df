"""Options shared by the commands that talk to a device (PORT, --baud, --reconnect, --timeout)."""
from __future__ import annotations

import argparse
import math
from typing import Callable

from ..transport import DEFAULT_BAUD


def add_link_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("port", metavar="PORT",
                   help="anything pyserial's serial_for_url accepts: /dev/ttyACM0, socket://127.0.0.1:5760, loop://")
    p.add_argument("--baud", type=int, default=DEFAULT_BAUD, help=f"baud rate (default {DEFAULT_BAUD})")
    p.add_argument("--timeout", type=float, default=5.0, metavar="S",
                   help="give up after S seconds without a byte from the device (default 5)")


def summary_line(rx, records: int, elapsed: float, reconnects: int = 0) -> str:
    lk, st = rx.link, rx.stats
    rate = records / elapsed if elapsed > 0 else 0.0
    return (f"{records} orientation records in {elapsed:.1f} s ({rate:.1f} Hz); frames {st.frames}, "
            f"lost {st.lost} in {st.gaps} gaps, CRC errors {lk.crc_errors}, framing errors "
            f"{lk.cobs_errors + lk.short_frames + lk.oversize}, device resets {st.resets}"
            + (f", reconnections {reconnects}" if reconnects else ""))


def positive(kind: str) -> Callable[[str], float]:
    """argparse type: a positive finite number; the error names the option's quantity (kind)."""
    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{kind} must be a number, got {text!r}") from None
        if not (math.isfinite(v) and v > 0):
            raise argparse.ArgumentTypeError(f"{kind} must be a positive finite number, got {text!r}")
        return v
    return parse
