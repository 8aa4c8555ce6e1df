"""imuq send PORT CMD [ARG]: device commands (rate, frames, start, stop, calibrate, reset, query, text, magcal)."""
from __future__ import annotations

import argparse
import os
import time
import math
from typing import List, Union

from .. import protocol as P
from ..errors import CliError
from ..session import Session
from ._common import add_link_args, resolve_port

COMMANDS = {
    "rate": "rate HZ: orientation output rate",
    "frames": "frames LIST: frames to stream, e.g. orientation,raw,status (or a number, 0x0003)",
    "start": "start streaming",
    "stop": "stop streaming",
    "calibrate": "calibrate [MS]: gyro-bias calibration, hold still (0/absent: device default)",
    "reset": "reboot the device (prints its boot hello)",
    "query": "print the device's hello and status",
    "text": "text on|off: plain-text lines instead of binary frames",
    "magcal": "magcal OX OY OZ M11 M12 M13 M21 M22 M23 M31 M32 M33 | identity: magnetometer calibration "
              "m = M (m_raw - offset), offset in uT",
}


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("send", help="send a command: " + ", ".join(COMMANDS),
                       description="Send a command to the device and wait for its acknowledgement.\n" +
                                   "\n".join(f"  {v}" for v in COMMANDS.values()),
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    add_link_args(p)
    p.add_argument("cmd", metavar="CMD", help="one of: " + ", ".join(COMMANDS)).completer = \
        lambda **_kw: sorted(COMMANDS)  # type: ignore[attr-defined]
    p.add_argument("arg", nargs="*", help="the command's argument")
    p.set_defaults(func=run, finish_args=_finish_args)


def _finish_args(args: argparse.Namespace) -> None:
    """PORT is optional: in `imuq send rate 200` argparse takes 'rate' for PORT; a PORT that is a command name (and
    no file) is the command, and the rest shifts by one."""
    if args.port is not None and args.port in COMMANDS and not os.path.exists(args.port):
        args.arg = [args.cmd] + args.arg
        args.port, args.cmd = None, args.port
    if args.cmd not in COMMANDS:
        raise CliError(f"unknown command {args.cmd!r} (one of: {', '.join(COMMANDS)})")
    build(args.cmd, args.arg)  # argument errors before a port is looked for
    resolve_port(args)


def parse_mask(words: List[str]) -> int:
    mask = 0
    for w in ",".join(words).split(","):
        w = w.strip().lower()
        if not w:
            continue
        if w in P.SEL_NAMES:
            mask |= P.SEL_NAMES[w]
        else:
            try:
                mask |= int(w, 0)
            except ValueError:
                raise CliError(f"unknown frame kind {w!r} (use {', '.join(P.SEL_NAMES)} or a number)") from None
    if not 0 <= mask <= 0xFFFF:
        raise CliError("frame mask out of range")
    return mask


def build(cmd: str, arg: List[str]) -> Union[P.Message, List[P.Message]]:
    def one_int(name: str, lo: int, hi: int, default: int = -1) -> int:
        if not arg and default >= 0:
            return default
        if len(arg) != 1:
            raise CliError(f"'{cmd}' takes one argument: {name}")
        try:
            v = int(arg[0], 0)
        except ValueError:
            raise CliError(f"'{cmd}': {name} must be an integer, not {arg[0]!r}") from None
        if not lo <= v <= hi:
            raise CliError(f"'{cmd}': {name} must be in {lo}..{hi}")
        return v

    if cmd == "rate":
        return P.SetRate(one_int("HZ", 1, 65535))
    if cmd == "frames":
        if not arg:
            raise CliError("'frames' takes a list, e.g. orientation,raw")
        return P.SetFrames(parse_mask(arg))
    if cmd == "calibrate":
        return P.Calibrate(one_int("MS", 0, 65535, default=0))
    if cmd == "magcal":
        if [a.lower() for a in arg] == ["identity"]:
            vals = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
        elif len(arg) == 12:
            try:
                vals = [float(a) for a in arg]
            except ValueError:
                raise CliError("'magcal': the offset and the matrix must be numbers") from None
        else:
            raise CliError("'magcal' takes 12 numbers (offset x y z in uT, then the 3x3 matrix row by row) or "
                           "'identity'")
        if not all(math.isfinite(v) for v in vals):
            raise CliError("'magcal': every value must be finite")
        try:
            return list(P.magcal_commands(vals[:3], [vals[3:6], vals[6:9], vals[9:12]]))
        except ValueError as exc:
            raise CliError(f"'magcal': {exc}") from None
    if cmd == "text":
        if len(arg) != 1 or arg[0].lower() not in ("on", "off", "1", "0"):
            raise CliError("'text' takes on or off")
        return P.SetTextMode(arg[0].lower() in ("on", "1"))
    if arg:
        raise CliError(f"'{cmd}' takes no argument")
    return {"start": P.Start, "stop": P.Stop, "reset": P.Reset, "query": P.Query}[cmd]()


def run(args: argparse.Namespace) -> int:
    built = build(args.cmd, args.arg)  # argument errors before the link is opened
    with Session(args.port, baud=args.baud) as sess:
        if isinstance(built, list):  # magcal: its parts, each acknowledged (the device applies it with the last)
            for part in built:
                sess.command(part, timeout=min(args.timeout, 3.0))
            cal = [v for m in built if isinstance(m, P.SetMagcal) for v in (m.v0, m.v1, m.v2)]
            print(f"ok: SET_MAGCAL ({len(built)} parts) offset {[v / 65536 for v in cal[:3]]} uT, matrix "
                  f"{[v / 65536 for v in cal[3:]]}")
            return 0
        msg = built
        sess.command(msg, timeout=min(args.timeout, 3.0))
        name = P.FrameType(msg.TYPE).name
        if isinstance(msg, P.Query):
            end = time.monotonic() + 2.0
            hello = status = None
            backlog = list(sess._backlog)
            while time.monotonic() < end and (hello is None or status is None):
                for ev in backlog + sess.poll():
                    if isinstance(ev, P.Hello) and ev.reason == P.HELLO_QUERY:
                        hello = ev
                    elif isinstance(ev, P.Status):
                        status = ev
                backlog = []
            print(f"hello: {hello.describe()}" if hello else "hello: none received")
            if status:
                print(f"status: sensor {status.sensor_text}, i2c errors {status.i2c_errors}, device drops "
                      f"{status.dropped_frames}, samples {status.samples}, bias [{status.bias_x / 65536:+.6f} "
                      f"{status.bias_y / 65536:+.6f} {status.bias_z / 65536:+.6f}] rad/s, filter flags "
                      f"0x{status.filter_flags:04x}, state 0x{status.state:02x}")
                print(f"losses: {status.losses_text()}")
                if status.has_mag:
                    print(f"magnetometer: {P.SENSOR_NAMES.get(status.mag_sensor or 0, status.mag_sensor)}, "
                          f"readings {status.mag_samples}, out of range {status.mag_overflows}, skipped "
                          f"{status.mag_skipped}, i2c errors {status.mag_errors}, heading flags "
                          f"0x{status.heading_flags or 0:04x}, calibration {','.join(map(str, status.mag_cal or ()))}")
            else:
                print("status: none received")
        elif isinstance(msg, P.Reset):
            end = time.monotonic() + 3.0
            hello = None
            backlog = list(sess._backlog)
            while time.monotonic() < end and hello is None:
                for ev in backlog + sess.poll():
                    if isinstance(ev, P.Hello) and ev.reason == P.HELLO_BOOT:
                        hello = ev
                backlog = []
            print(f"ok: {name}; device rebooted: {hello.describe()}" if hello
                  else f"ok: {name} acknowledged; no boot hello within 3 s")
        else:
            print(f"ok: {name} {' '.join(args.arg)}".rstrip())
    return 0
